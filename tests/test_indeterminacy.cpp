// Force indeterminacy (SPEC §6): closed-form counts on tiny clusters and regular lattices, a
// lattice with known mechanisms, SPQR ranks against a dense SVD, statuses files, mobilization.
//
// Closed forms used below (derivations in docs/indeterminacy.md):
// - any tree (a chain) carries no self-stress: h = 0, rank = unknowns;
// - free clusters keep their 6 rigid motions (3 translations, 3 rotations); a frictional grain
//   with 2 contacts also spins about the line through its contact points;
// - simple cubic (SC) n^3, frictionless: every lattice row carries its own uniform force, so
//   h = 3 n^2 (minus 3 with stress rows), and every row slides rigidly across: k = 3 n^2;
// - SC frictional: k = 3 for odd n; for even n the lattice is bipartite and the gear modes
//   (checkerboard rotations about one axis, any profile along that axis) add 3 n: k = 3n + 3;
// - FCC frictionless (nearest-neighbour central forces, mechanically stable): k = 3.
// h follows from h - k = unknowns - dofs.
#include "network_builders.hpp"
#include "quasigran/io/state_io.hpp"
#include "quasigran/statics/indeterminacy.hpp"

#include <Eigen/SVD>
#include <gtest/gtest.h>

#include <cstdio>
#include <fstream>

using namespace qg;
using namespace qg::statics;

namespace {

IndeterminacyCounts counts_of(const Network& net, const std::vector<Vec3>& slip = {}) {
  ForceIndeterminacy fi;
  fi.compute(net, slip);
  EXPECT_TRUE(fi.info().ok()) << fi.info().message;
  const IndeterminacyCounts& c = fi.counts();
  EXPECT_EQ(c.h - c.k, c.unknowns - c.dofs);  // exact, whatever the rank
  return c;
}

// Rank from the singular values, with the size of the gap at the cut reported.
struct DenseRank {
  int rank = 0;
  double gap = 0;  // sigma_rank / sigma_{rank+1} (inf when full rank)
};
// JacobiSVD for the small lattices: Eigen 3.4's BDCSVD, built with -O3 -march=native, returned
// a spurious singular value of 2.8e-8 (instead of ~1e-15) on the frictionless SC lattice, whose
// spectrum is highly degenerate. The disordered packings are too large for Jacobi; their
// spectra are not degenerate, and the gap at the cut is checked.
DenseRank dense_rank(const SparseMatrix& A) {
  const Eigen::MatrixXd M(A);
  const Eigen::VectorXd s = M.size() < 200000 ? Eigen::VectorXd(Eigen::JacobiSVD<Eigen::MatrixXd>(M).singularValues())
                                              : Eigen::VectorXd(Eigen::BDCSVD<Eigen::MatrixXd>(M).singularValues());
  DenseRank r;
  if (!s.size()) return r;
  const double tol = 1e-9 * s[0];
  while (r.rank < s.size() && s[r.rank] > tol) ++r.rank;
  r.gap = r.rank < s.size() ? s[r.rank - 1] / std::max(s[r.rank], 1e-300) : INFINITY;
  return r;
}

void expect_counts(const Network& net, int unknowns, int dofs, int h, int k) {
  const IndeterminacyCounts c = counts_of(net);
  EXPECT_EQ(c.unknowns, unknowns);
  EXPECT_EQ(c.dofs, dofs);
  EXPECT_EQ(c.h, h);
  EXPECT_EQ(c.k, k);
  const DenseRank d = dense_rank(equilibrium_matrix(net));
  EXPECT_EQ(d.rank, c.rank) << "dense SVD disagrees with SuiteSparseQR";
  EXPECT_GT(d.gap, 1e6);
}

std::string data(const std::string& rel) { return std::string(QG_DATA_DIR) + "/" + rel; }

}  // namespace

TEST(Indeterminacy, FreeChains) {
  for (int n : {2, 3, 6}) {
    const auto g = test::chain(n);
    // Frictionless: n - 1 normal forces, 3n translation DOFs, k = 3n - (n - 1) = 2n + 1 (each
    // grain moves freely sideways).
    expect_counts(test::make_network(g, 0.0, StrainDofs::None), n - 1, 3 * n, 0, 2 * n + 1);
    // Frictional: each grain can turn about any axis through a contact point, k = 3n + 3.
    expect_counts(test::make_network(g, 0.3, StrainDofs::None), 3 * (n - 1), 6 * n, 0, 3 * n + 3);
  }
}

TEST(Indeterminacy, FreeTriangleAndTetrahedron) {
  // Frictionless: the 2 (triangle) or 3 (tetrahedron) normal forces on a grain are linearly
  // independent, so they vanish: h = 0; both frameworks are rigid: k = 6 rigid motions.
  expect_counts(test::make_network(test::triangle(), 0.0, StrainDofs::None), 3, 9, 0, 6);
  expect_counts(test::make_network(test::tetrahedron(), 0.0, StrainDofs::None), 6, 12, 0, 6);
  // Frictional triangle: a grain with two contacts balances only forces along the line through
  // its contact points, and the three lines are not compatible: h = 0; k = 6 + 3 spins.
  const Network tri = test::make_network(test::triangle(), 0.3, StrainDofs::None);
  expect_counts(tri, 9, 18, 0, 9);
  EXPECT_EQ(free_spin_count(tri), 3);
  // Frictional tetrahedron: 4 bodies, 6 ball joints: 6 (4 - 1) - 3 * 6 = 0 internal mobility.
  expect_counts(test::make_network(test::tetrahedron(), 0.3, StrainDofs::None), 18, 24, 0, 6);
}

TEST(Indeterminacy, SlidingContactIsOneUnknown) {
  Network net = test::make_network(test::chain(3), 0.3, StrainDofs::None);
  net.contacts[0].status = ContactStatus::Sliding;
  net.contacts[0].ft = 0.3 * net.contacts[0].t1;
  net.assign_rows();
  const IndeterminacyCounts c = counts_of(net);
  EXPECT_EQ(c.unknowns, 1 + 3);
  EXPECT_EQ(c.h, 0);
  EXPECT_EQ(c.k, 18 - 4);
  // No tangential force and no slip direction: the sliding force has no known direction.
  net.contacts[0].ft = Vec3::Zero();
  EXPECT_THROW(equilibrium_matrix(net), Error);
  // A given slip direction is used instead (its normal part dropped).
  std::vector<Vec3> slip(net.contacts.size(), Vec3::Zero());
  slip[0] = net.contacts[0].t2 + net.contacts[0].n;
  EXPECT_EQ(counts_of(net, slip).rank, 4);
}

TEST(Indeterminacy, SimpleCubicFrictionless) {
  const int n = 3, N = n * n * n;
  const auto g = test::simple_cubic(n);
  expect_counts(test::make_network(g, 0.0, StrainDofs::None), 3 * N, 3 * N, 3 * n * n, 3 * n * n);
  expect_counts(test::make_network(g, 0.0, StrainDofs::Diagonal), 3 * N, 3 * N + 3, 3 * n * n - 3, 3 * n * n);
}

TEST(Indeterminacy, SimpleCubicFrictionalOddHasOnlyTranslations) {
  const int n = 3, N = n * n * n;
  const auto g = test::simple_cubic(n);
  expect_counts(test::make_network(g, 0.3, StrainDofs::None), 9 * N, 6 * N, 3 * N + 3, 3);
  // With the stress rows: h = 3N exactly, the paper's 3 N* at z = 6.
  expect_counts(test::make_network(g, 0.3, StrainDofs::Diagonal), 9 * N, 6 * N + 3, 3 * N, 3);
}

TEST(Indeterminacy, SimpleCubicFrictionalEvenHasGearMechanisms) {
  const int n = 4, N = n * n * n;
  const Network net = test::make_network(test::simple_cubic(n), 0.3, StrainDofs::Diagonal);
  expect_counts(net, 9 * N, 6 * N + 3, 3 * N + 3 * n, 3 * n + 3);
  const IndeterminacyCounts c = counts_of(net);
  EXPECT_EQ(c.trivial(), 3);
  EXPECT_EQ(c.nontrivial_mechanisms(), 3 * n);
  // A gear mode: alternating rotations about z in every layer leave every contact still.
  Eigen::VectorXd q = Eigen::VectorXd::Zero(net.dofs.size());
  for (int a = 0; a < N; ++a) {
    const int i = a / (n * n), j = (a / n) % n;
    q[net.dofs.rotation(a) + 2] = (i + j) % 2 ? 1.0 : -1.0;
  }
  const Eigen::VectorXd delta = rigidity_matrix(net) * q;
  EXPECT_LT(delta.lpNorm<Eigen::Infinity>(), 1e-15);
}

TEST(Indeterminacy, FccFrictionlessIsRigid) {
  const auto g = test::fcc(2);
  const int N = static_cast<int>(g.x.size());
  expect_counts(test::make_network(g, 0.0, StrainDofs::None), 6 * N, 3 * N, 3 * N + 3, 3);
  expect_counts(test::make_network(g, 0.0, StrainDofs::Diagonal), 6 * N, 3 * N + 3, 3 * N, 3);
}

TEST(Indeterminacy, FccFrictionalAgreesWithSvd) {
  const auto g = test::fcc(2);
  const Network net = test::make_network(g, 0.3, StrainDofs::Diagonal);
  const IndeterminacyCounts c = counts_of(net);
  EXPECT_EQ(dense_rank(equilibrium_matrix(net)).rank, c.rank);
  EXPECT_GE(c.k, 3);
}

TEST(Indeterminacy, PackingRankMatchesDenseSvd) {
  const State s = read_state(data("packings/mu03-250.state"));
  for (const bool sticking : {true, false}) {
    NetworkSettings ns;
    ns.all_sticking = sticking;
    Network net = extract_network(s, ns);
    if (!sticking) {
      // Make every 5th contact sliding (along its stored ft, or t1 when that is zero), to
      // exercise the one-unknown columns on a disordered network.
      std::vector<Vec3> slip(net.contacts.size(), Vec3::Zero());
      for (std::size_t c = 0; c < net.contacts.size(); c += 5)
        if (net.contacts[c].status == ContactStatus::Sticking) {
          net.contacts[c].status = ContactStatus::Sliding;
          slip[c] = net.contacts[c].t1;
        }
      net.assign_rows();
      const IndeterminacyCounts c = counts_of(net, slip);
      const DenseRank d = dense_rank(equilibrium_matrix(net, slip));
      EXPECT_EQ(d.rank, c.rank);
      EXPECT_GT(d.gap, 1e4);
      continue;
    }
    const IndeterminacyCounts c = counts_of(net);
    const DenseRank d = dense_rank(equilibrium_matrix(net));
    EXPECT_EQ(d.rank, c.rank);
    EXPECT_GT(d.gap, 1e4);
    EXPECT_GE(c.k, c.trivial());
  }
}

TEST(Indeterminacy, ShippedAStateNearThreePerGrain) {
  const State s = read_state(data("states/A-1-100000.state"));
  const Network net = extract_network(s);
  const IndeterminacyCounts c = counts_of(net);
  EXPECT_EQ(c.sliding, 0);
  // z* ~ 6.1: h = 9 N* z*/6 - (6 N* + 3 - k), close to 3 N*.
  EXPECT_GT(c.h_per_grain(), 2.8);
  EXPECT_LT(c.h_per_grain(), 3.6);
  EXPECT_GE(c.k, c.trivial());
}

TEST(Indeterminacy, StatusesFile) {
  // The shipped states are at rest: no contact is at the Coulomb limit. Make every 7th force-
  // carrying contact sliding (along its stored ft) through a file, and compare with the same
  // statuses set directly.
  const State s = read_state(data("states/C-1-100000.state"));
  Network own = extract_network(s);
  std::vector<ContactStatus> st(s.contacts.size(), ContactStatus::Open);
  for (std::size_t c = 0; c < own.contacts.size(); ++c) {
    auto& nc = own.contacts[c];
    if (nc.status == ContactStatus::Sticking && c % 7 == 0) nc.status = ContactStatus::Sliding;
    st[nc.state_index] = nc.status;
  }
  own.assign_rows();
  const std::string path = testing::TempDir() + "/qg_statuses.txt";
  {
    std::ofstream out(path);
    out << "# statuses\n";
    for (auto x : st) out << to_string(x) << "\n";
  }
  Network net = extract_network(s);  // all sticking
  const auto slip = apply_statuses(net, s.contacts.size(), read_statuses(path));
  const IndeterminacyCounts from_file = counts_of(net, slip), direct = counts_of(own);
  EXPECT_GT(from_file.sliding, 0);
  EXPECT_EQ(from_file.sliding, direct.sliding);
  EXPECT_EQ(from_file.unknowns, direct.unknowns);
  EXPECT_EQ(from_file.rank, direct.rank);
  // Wrong length.
  StatusList short_list = read_statuses(path);
  short_list.status.pop_back();
  short_list.slip.pop_back();
  Network n2 = extract_network(s);
  EXPECT_THROW(apply_statuses(n2, s.contacts.size(), short_list), Error);
  // Bad words and bad slip directions name the line.
  {
    std::ofstream out(path);
    out << "sticking\nslipping\n";
  }
  try {
    read_statuses(path);
    FAIL();
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find(":2: unknown contact status 'slipping'"), std::string::npos) << e.what();
  }
  {
    std::ofstream out(path);
    out << "sliding 0 0 0\n";
  }
  EXPECT_THROW(read_statuses(path), Error);
  EXPECT_THROW(read_statuses(path + ".missing"), Error);
  std::remove(path.c_str());
}

TEST(Indeterminacy, MobilizationOfShippedStates) {
  for (const char* name : {"states/A-1-100000.state", "states/C-1-100000.state"}) {
    const Network net = extract_network(read_state(data(name)));
    const Mobilization m = mobilization(net);
    EXPECT_EQ(m.above_one, 0u) << name;
    EXPECT_LT(m.max, 1.0) << name;  // at rest, nothing slides
    EXPECT_GT(m.min_distance, 0.0) << name;
    std::size_t total = 0;
    for (auto k : m.counts) total += k;
    EXPECT_EQ(total, m.contacts) << name;
    EXPECT_EQ(m.contacts, net.contacts.size() - net.count(ContactStatus::Open)) << name;
  }
}

// Progress reports around the rank QR: 0 of 1 before, 1 of 1 with the rank after.
TEST(Indeterminacy, ReportsProgressAroundTheRank) {
  const Network net = extract_network(read_state(data("states/A-1-100000.state")));
  std::vector<Progress> reports;
  IndeterminacySettings is;
  is.progress = [&](const Progress& p) { reports.push_back(p); };
  ForceIndeterminacy fi(is);
  fi.compute(net);
  ASSERT_TRUE(fi.info().ok()) << fi.info().message;
  ASSERT_EQ(reports.size(), 2u);
  EXPECT_EQ(std::string(reports[0].stage), "rank");
  EXPECT_EQ(reports[0].done, 0);
  EXPECT_EQ(reports[1].done, 1);
  EXPECT_EQ(reports[1].value, fi.counts().rank);
}
