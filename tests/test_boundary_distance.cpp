// Distance of the stored forces from the boundary of the admissible force set (SPEC §6,
// statics/indeterminacy.hpp, docs/indeterminacy.md): the one-contact cone problem against brute
// force, closed forms on lattices and isostatic clusters, the projector blocks against a dense SVD
// on a 250-grain packing, and the minimizing self-stress checked independently (equilibrium from
// G, cones contact by contact) after a random admissible perturbation.
//
// Closed form (frictionless simple cubic n^3, unit normal forces): the self-stresses are the
// force profiles constant along every lattice row (h = 3 n^2); with the normal-stress rows, the
// row forces of each direction also sum to zero. Unloading one contact to fn = 0 means unloading
// its whole row (n contacts by 1) and, with stress rows, reloading the n^2 - 1 other rows of that
// direction by 1/(n^2 - 1): |d|^2 = n + n / (n^2 - 1) = n^3 / (n^2 - 1) (no stress rows: n). So
// P_cc = (n^2 - 1) / n^3 (resp. 1/n) for every contact.
#include "network_builders.hpp"
#include "quasigran/io/state_io.hpp"
#include "quasigran/statics/indeterminacy.hpp"

#include <Eigen/Eigenvalues>
#include <Eigen/QR>
#include <Eigen/SVD>
#include <gtest/gtest.h>

#include <random>
#include <string>
#include <vector>

using namespace qg;
using namespace qg::statics;

namespace {

std::string data(const std::string& rel) { return std::string(QG_DATA_DIR) + "/" + rel; }

const BoundaryDistanceResult& distance_of(AdmissibleBoundaryDistance& bd, const Network& net,
                                          const std::vector<Vec3>& slip = {}) {
  bd.compute(net, slip);
  EXPECT_TRUE(bd.info().ok()) << bd.info().message;
  return bd.result();
}

// Brute force of the one-contact problem: points t u(phi) of the cone surface (and, for a
// singular block, only those in y0 + range(P)), the smallest (p - y0)^T P^+ (p - y0).
double brute_cone_distance(const Eigen::Vector3d& y0, const Eigen::Matrix3d& P, double mu) {
  Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> es(P);
  const Eigen::Vector3d lam = es.eigenvalues();
  const Eigen::Matrix3d V = es.eigenvectors();
  Eigen::Matrix3d Wp = Eigen::Matrix3d::Zero();
  int rank = 0;
  for (int k = 0; k < 3; ++k)
    if (lam[k] > 1e-10) {
      Wp += V.col(k) * V.col(k).transpose() / lam[k];
      ++rank;
    }
  double best = INFINITY;
  const int nphi = 200000;
  for (int k = 0; k < nphi; ++k) {
    const double phi = 2 * M_PI * k / nphi;
    const Eigen::Vector3d u(1, mu * std::cos(phi), mu * std::sin(phi));
    std::vector<double> ts;
    if (rank == 3) {
      // Closest point of the ray t u in the metric (a dense scan of phi, no refinement).
      ts.push_back(u.dot(Wp * y0) / u.dot(Wp * u));
    } else if (rank == 2) {
      const Eigen::Vector3d v0 = V.col(0);  // the null direction: (p - y0) . v0 = 0
      if (std::abs(v0.dot(u)) > 1e-14) ts.push_back(v0.dot(y0) / v0.dot(u));
    } else if (rank == 1) {
      // p - y0 along V.col(2): two null directions; least squares in t, then keep exact hits.
      const Eigen::Vector3d a = V.col(0), b = V.col(1);
      const double t1 = a.dot(u) != 0 ? a.dot(y0) / a.dot(u) : 0;
      if (std::abs(b.dot(t1 * u - y0)) < 1e-9 * y0.norm()) ts.push_back(t1);
    }
    for (double t : ts) {
      if (t < 0) continue;
      const Eigen::Vector3d e = t * u - y0;
      best = std::min(best, e.dot(Wp * e));
    }
  }
  return std::sqrt(best);
}

Eigen::Matrix3d random_projector_block(std::mt19937& rng, int rank) {
  std::normal_distribution<double> g;
  Eigen::Matrix3d M;
  for (int a = 0; a < 3; ++a)
    for (int b = 0; b < 3; ++b) M(a, b) = g(rng);
  const Eigen::Matrix3d Q = Eigen::HouseholderQR<Eigen::Matrix3d>(M).householderQ();
  Eigen::Vector3d lam = Eigen::Vector3d::Zero();
  std::uniform_real_distribution<double> u(0.05, 1.0);
  for (int k = 0; k < rank; ++k) lam[k] = u(rng);
  return Q * lam.asDiagonal() * Q.transpose();
}

// Is f (G row layout) inside every contact's cone? Returns the worst violation / <fn>.
double worst_cone_violation(const Network& net, const Eigen::VectorXd& f, double mean_fn) {
  double worst = -INFINITY;
  for (const auto& c : net.contacts) {
    if (c.status == ContactStatus::Open) continue;
    const double fn = f[c.row];
    worst = std::max(worst, -fn / mean_fn);
    if (c.rows() == 3) worst = std::max(worst, (std::hypot(f[c.row + 1], f[c.row + 2]) - net.material.mu * fn) / mean_fn);
  }
  return worst;
}

double slack(const Network& net, const NetworkContact& c, const Eigen::VectorXd& f) {
  if (c.rows() == 1) return f[c.row];
  return net.material.mu * f[c.row] - std::hypot(f[c.row + 1], f[c.row + 2]);
}

}  // namespace

TEST(BoundaryDistance, OneContactAgainstBruteForce) {
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> u(0, 1);
  const double mu = 0.3;
  for (int rank = 1; rank <= 3; ++rank)
    for (int trial = 0; trial < 6; ++trial) {
      const Eigen::Matrix3d P = random_projector_block(rng, rank);
      const double m = 0.95 * u(rng), ang = 2 * M_PI * u(rng);
      const Eigen::Vector3d y0(1, m * mu * std::cos(ang), m * mu * std::sin(ang));
      Eigen::Vector3d p;
      int r = -1;
      const double d = cone_boundary_distance(y0, P, 3, mu, 1e-10, 256, &p, &r);
      EXPECT_EQ(r, rank);
      const double b = brute_cone_distance(y0, P, mu);
      // The brute force only samples: it is never below the exact minimum, and close to it.
      EXPECT_LE(d, b * (1 + 1e-9)) << "rank " << rank;
      EXPECT_NEAR(d, b, 2e-3 * b) << "rank " << rank;
      // The returned point is on the cone surface, in y0 + range(P), and at the distance returned.
      EXPECT_NEAR(mu * p[0], std::hypot(p[1], p[2]), 1e-9);
      Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> es(P);
      const Eigen::Vector3d e = p - y0;
      double w = 0;
      for (int k = 0; k < 3; ++k) {
        const double c = es.eigenvectors().col(k).dot(e);
        if (es.eigenvalues()[k] > 1e-10) w += c * c / es.eigenvalues()[k];
        else EXPECT_NEAR(c, 0, 1e-9);
      }
      EXPECT_NEAR(std::sqrt(w), d, 1e-9 * d);
      // Metric >= identity: never below the Euclidean distance to the cone.
      EXPECT_GE(d, (mu * y0[0] - std::hypot(y0[1], y0[2])) / std::sqrt(1 + mu * mu) * (1 - 1e-12));
    }
  // P = lambda I: the Euclidean cone distance divided by sqrt(lambda), exactly.
  for (double lam : {1.0, 0.25}) {
    const Eigen::Vector3d y0(2, 0.1, -0.3);
    const double d = cone_boundary_distance(y0, lam * Eigen::Matrix3d::Identity(), 3, mu, 1e-10, 256, nullptr, nullptr);
    EXPECT_NEAR(d, (mu * 2 - std::hypot(0.1, 0.3)) / std::sqrt(1 + mu * mu) / std::sqrt(lam), 1e-13);
  }
  // Rank 0: determined, infinite; one unknown: y0 / sqrt(P).
  EXPECT_EQ(cone_boundary_distance(Eigen::Vector3d(1, 0, 0), Eigen::Matrix3d::Zero(), 3, mu, 1e-10, 256, nullptr,
                                   nullptr),
            INFINITY);
  Eigen::Matrix3d p1 = Eigen::Matrix3d::Zero();
  p1(0, 0) = 0.25;
  EXPECT_NEAR(cone_boundary_distance(Eigen::Vector3d(3, 0, 0), p1, 1, mu, 1e-10, 256, nullptr, nullptr), 6, 1e-14);
}

TEST(BoundaryDistance, SimpleCubicFrictionlessClosedForm) {
  for (const int n : {3, 4}) {
    for (const auto strains : {StrainDofs::None, StrainDofs::Diagonal}) {
      const Network net = test::make_network(test::simple_cubic(n), 0.0, strains);
      BoundaryDistanceSettings bs;
      bs.all_contacts = true;
      AdmissibleBoundaryDistance bd(bs);
      const auto& r = distance_of(bd, net);
      const double n3 = double(n) * n * n;
      const double pcc = strains == StrainDofs::None ? 1.0 / n : (n * n - 1.0) / n3;
      EXPECT_EQ(r.h, strains == StrainDofs::None ? 3 * n * n : 3 * n * n - 3);
      EXPECT_NEAR(r.trace_sum, r.h, 1e-9 * r.h);
      EXPECT_EQ(r.determined, 0);
      ASSERT_EQ(r.contacts.size(), net.contacts.size());
      for (const auto& c : r.contacts) {
        EXPECT_NEAR(c.trace, pcc, 1e-12);
        EXPECT_NEAR(c.distance, 1 / std::sqrt(pcc), 1e-10);
        EXPECT_EQ(c.cone_distance, 1.0);
      }
      EXPECT_NEAR(r.distance, 1 / std::sqrt(pcc), 1e-10);
      // The minimizing self-stress: the contact's row unloaded by 1, the other rows of its
      // direction reloaded by 1 / (n^2 - 1) (with stress rows), nothing else.
      const Eigen::VectorXd d = bd.minimizing_self_stress(r.argmin);
      const NetworkContact& c0 = net.contacts[r.contacts[r.argmin].contact];
      const double other = strains == StrainDofs::None ? 0.0 : 1.0 / (n * n - 1.0);
      int unloaded = 0;
      for (const auto& c : net.contacts) {
        const double v = d[c.row];
        if (std::abs(c.n.dot(c0.n)) < 0.5) {
          EXPECT_NEAR(v, 0, 1e-12);
        } else if (std::abs(v + 1) < 1e-9) {
          ++unloaded;
        } else {
          EXPECT_NEAR(v, other, 1e-12);
        }
      }
      EXPECT_EQ(unloaded, n);
    }
  }
}

TEST(BoundaryDistance, IsostaticClustersAreDetermined) {
  for (const double mu : {0.0, 0.3})
    for (const auto& g : {test::tetrahedron(), test::triangle(), test::chain(4)}) {
      const Network net = test::make_network(g, mu, StrainDofs::None);
      BoundaryDistanceSettings bs;
      bs.all_contacts = true;
      AdmissibleBoundaryDistance bd(bs);
      const auto& r = distance_of(bd, net);
      EXPECT_EQ(r.h, 0);
      EXPECT_EQ(r.determined, static_cast<int>(net.contacts.size()));
      EXPECT_EQ(r.distance, INFINITY);
      EXPECT_EQ(r.argmin, -1);
      EXPECT_NEAR(r.trace_sum, 0, 1e-12);
    }
}

TEST(BoundaryDistance, PackingBlocksMatchDenseSvd) {
  const State s = read_state(data("packings/mu03-250.state"));
  for (const bool sticking : {true, false}) {
    NetworkSettings ns;
    ns.all_sticking = true;
    Network net = extract_network(s, ns);
    std::vector<Vec3> slip;
    if (!sticking) {
      // Every 5th contact sliding along its stored ft (when it has one).
      slip.assign(net.contacts.size(), Vec3::Zero());
      for (std::size_t c = 0; c < net.contacts.size(); c += 5)
        if (net.contacts[c].status == ContactStatus::Sticking && net.contacts[c].ft.norm() > 1e-6 * net.contacts[c].fn)
          net.contacts[c].status = ContactStatus::Sliding;
      net.assign_rows();
    }
    BoundaryDistanceSettings bs;
    bs.keep_blocks = true;
    bs.all_contacts = true;
    AdmissibleBoundaryDistance bd(bs);
    const auto& r = distance_of(bd, net, slip);
    // Dense: weighted A (a sliding unknown fn counts |f| = fn sqrt(1 + mu^2)), thin SVD, P = I - V_r V_r^T.
    Eigen::MatrixXd A(equilibrium_matrix(net, slip));
    const UnknownLayout u = unknown_layout(net);
    const double w = std::sqrt(1 + net.material.mu * net.material.mu);
    for (std::size_t c = 0; c < net.contacts.size(); ++c)
      if (net.contacts[c].status == ContactStatus::Sliding) A.col(u.first[c]) /= w;
    Eigen::BDCSVD<Eigen::MatrixXd> svd(A, Eigen::ComputeThinV);
    const Eigen::VectorXd sv = svd.singularValues();
    int rank = 0;
    while (rank < sv.size() && sv[rank] > 1e-9 * sv[0]) ++rank;
    EXPECT_EQ(rank, r.rank);
    const Eigen::MatrixXd Vr = svd.matrixV().leftCols(rank);
    double worst = 0, worst_d = 0;
    for (std::size_t k = 0; k < r.contacts.size(); ++k) {
      const auto& cd = r.contacts[k];
      const int f = u.first[cd.contact], m = cd.unknowns;
      const Eigen::MatrixXd Pd =
          Eigen::MatrixXd::Identity(m, m) - Vr.middleRows(f, m) * Vr.middleRows(f, m).transpose();
      worst = std::max(worst, (Pd - r.blocks[k].topLeftCorner(m, m)).cwiseAbs().maxCoeff());
      // The distance from the dense block.
      Eigen::Matrix3d P3 = Eigen::Matrix3d::Zero();
      P3.topLeftCorner(m, m) = Pd;
      const NetworkContact& nc = net.contacts[cd.contact];
      Eigen::Vector3d y0 = m == 3 ? Eigen::Vector3d(nc.fn, nc.ft.dot(nc.t1), nc.ft.dot(nc.t2))
                                  : Eigen::Vector3d(w * nc.fn, 0, 0);
      const double dd = cone_boundary_distance(y0, P3, m, net.material.mu, 1e-10, 256, nullptr, nullptr);
      if (std::isfinite(dd) || std::isfinite(cd.distance))
        worst_d = std::max(worst_d, std::abs(dd - cd.distance) / cd.distance);
      EXPECT_GE(cd.distance, cd.cone_distance * (1 - 1e-12));
    }
    EXPECT_LT(worst, 1e-9) << (sticking ? "all sticking" : "with sliding contacts");
    EXPECT_LT(worst_d, 1e-7);
    EXPECT_NEAR(r.trace_sum, r.h, 1e-8 * r.h);
    if (!sticking) {
      EXPECT_GT(net.count(ContactStatus::Sliding), 50u);
    }
  }
}

TEST(BoundaryDistance, MinimumIsAttainedAfterRandomPerturbation) {
  const State s = read_state(data("packings/mu03-250.state"));
  Network net = extract_network(s);
  ASSERT_EQ(net.count(ContactStatus::Sliding), 0u);
  AdmissibleBoundaryDistance bd0;
  const auto r0 = distance_of(bd0, net);
  ASSERT_TRUE(std::isfinite(r0.distance));
  // A random self-stress (dense null space of A) of norm 0.5 r0: f0 + delta stays admissible.
  const SparseMatrix Asp = equilibrium_matrix(net);
  const Eigen::MatrixXd A(Asp);
  Eigen::BDCSVD<Eigen::MatrixXd> svd(A, Eigen::ComputeFullV);
  const int rank = r0.rank;
  const Eigen::MatrixXd N = svd.matrixV().rightCols(A.cols() - rank);
  std::mt19937 rng(11);
  std::normal_distribution<double> g;
  Eigen::VectorXd coef(N.cols());
  for (int k = 0; k < coef.size(); ++k) coef[k] = g(rng);
  Eigen::VectorXd delta = N * coef;
  delta *= 0.5 * r0.distance / delta.norm();
  for (auto& c : net.contacts) {
    const int f = c.row;  // all sticking: G rows = unknowns
    c.fn += delta[f];
    c.ft += delta[f + 1] * c.t1 + delta[f + 2] * c.t2;
  }
  const Eigen::VectorXd f0 = contact_forces(net);
  AdmissibleBoundaryDistance bd;
  const auto& r = distance_of(bd, net);
  ASSERT_GE(r.argmin, 0);
  // The perturbation moved f0 by 0.5 r0: the new distance is within [0.5 r0, 1.5 r0].
  EXPECT_GE(r.distance, 0.5 * r0.distance * (1 - 1e-9));
  EXPECT_LE(r.distance, 1.5 * r0.distance * (1 + 1e-9));
  const Eigen::VectorXd d = bd.minimizing_self_stress(r.argmin);
  // Independently of A: G^T d = 0 (a self-stress: no net force, torque or normal stress).
  const SparseMatrix G = rigidity_matrix(net);
  const Eigen::VectorXd res = G.transpose() * d;
  double gmax = 0;
  for (int k = 0; k < G.outerSize(); ++k)
    for (SparseMatrix::InnerIterator it(G, k); it; ++it) gmax = std::max(gmax, std::abs(it.value()));
  EXPECT_LT(res.cwiseAbs().maxCoeff(), 1e-10 * d.norm() * gmax);
  EXPECT_NEAR(d.norm(), r.distance, 1e-9 * r.distance);
  // f0 + d admissible, contact c* on its cone's boundary.
  const Eigen::VectorXd f1 = f0 + d;
  EXPECT_LT(worst_cone_violation(net, f1, r.mean_fn), 1e-9);
  const NetworkContact& cstar = net.contacts[r.contacts[r.argmin].contact];
  EXPECT_NEAR(slack(net, cstar, f1) / r.mean_fn, 0, 1e-9);
  // Slightly beyond (1.001 d), contact c* leaves its cone: the boundary of the set is crossed there.
  EXPECT_LT(slack(net, cstar, f0 + 1.001 * d), 0);
  // Any self-stress shorter than r keeps every contact inside its cone (random directions).
  for (int trial = 0; trial < 200; ++trial) {
    for (int k = 0; k < coef.size(); ++k) coef[k] = g(rng);
    Eigen::VectorXd e = N * coef;
    // Express e (unknowns = G rows here) at norm 0.999 r.
    e *= 0.999 * r.distance / e.norm();
    EXPECT_LT(worst_cone_violation(net, f0 + e, r.mean_fn), 0) << "trial " << trial;
  }
}

TEST(BoundaryDistance, ShippedAState) {
  const State s = read_state(data("states/A-1-100000.state"));
  const Network net = extract_network(s, NetworkSettings{StrainDofs::Diagonal, false});
  BoundaryDistanceSettings bs;
  bs.all_contacts = true;
  AdmissibleBoundaryDistance bd(bs);
  const auto& r = distance_of(bd, net);
  // The pruned evaluation (by increasing cone distance, stopped by the lower bound) finds the same
  // minimum, at the same contact, from far fewer contacts.
  AdmissibleBoundaryDistance pruned;
  const auto& rp = distance_of(pruned, net);
  EXPECT_EQ(rp.distance, r.distance);
  EXPECT_EQ(rp.contacts[rp.argmin].contact, r.contacts[r.argmin].contact);
  EXPECT_LT(rp.contacts.size(), r.contacts.size() / 10);
  EXPECT_EQ(rp.carrying, static_cast<int>(r.contacts.size()));
  ForceIndeterminacy fi;
  fi.compute(net);
  EXPECT_EQ(r.rank, fi.counts().rank);
  EXPECT_EQ(r.h, fi.counts().h);
  EXPECT_NEAR(r.trace_sum, r.h, 1e-7 * r.h);
  EXPECT_GE(r.distance, r.cone_distance);
  for (const auto& c : r.contacts) EXPECT_GE(c.distance, c.cone_distance * (1 - 1e-12));
  EXPECT_TRUE(std::isfinite(r.distance));
}

// Progress reports: one before the QR, then one per evaluated contact with the running minimum;
// the last carries the result's minimum. Reporting changes nothing in the result.
TEST(BoundaryDistance, ReportsProgressPerEvaluatedContact) {
  const State s = read_state(data("states/A-1-100000.state"));
  const Network net = extract_network(s, NetworkSettings{StrainDofs::Diagonal, false});
  std::vector<Progress> reports;
  std::vector<std::string> stages;
  BoundaryDistanceSettings bs;
  bs.progress = [&](const Progress& p) {
    reports.push_back(p);
    stages.emplace_back(p.stage);
  };
  AdmissibleBoundaryDistance bd(bs);
  const auto& r = distance_of(bd, net);
  ASSERT_EQ(reports.size(), r.contacts.size() + 1);
  EXPECT_EQ(stages.front(), "boundary distance: QR");
  for (std::size_t k = 1; k < reports.size(); ++k) {
    EXPECT_EQ(stages[k], "boundary distance: contacts");
    EXPECT_EQ(reports[k].done, static_cast<long>(k));
    EXPECT_EQ(reports[k].total, r.carrying);
    if (k > 1) {
      EXPECT_LE(reports[k].value, reports[k - 1].value);  // the running minimum only falls
    }
  }
  EXPECT_EQ(reports.back().value, r.distance);
  AdmissibleBoundaryDistance silent;
  EXPECT_EQ(distance_of(silent, net).distance, r.distance);
}
