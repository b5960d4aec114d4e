// Rigid-limit capacity (SPEC §6) on a lattice whose limit load is known in closed form.
//
// FCC, cube axes along the cell, triaxial compression along x (sigma_22 = sigma_33 = P):
// - lower bound: the 4 contact directions (1, +-1, 0), (1, 0, +-1) all at fn = F with
//   ft = mu F in their tangent plane towards +x, the 2 directions (0, 1, +-1) unloaded. Every
//   grain is balanced (a Bravais lattice: each direction pulls equally on both sides; the torques
//   of the pairs (1, 1, 0), (1, -1, 0) cancel), and sigma_11 / sigma_22 = 2 (1 + mu) / (1 - mu);
// - upper bound: the affine motion with strain rate diag(1, -a, -a), a = (1 + mu) / (1 - mu),
//   and no rotation makes every contact open or slide with f . delta <= 0 for every f in its
//   cone, so sigma_11 - 2 a P <= 0.
// Hence q/P = 2a - 1 = (1 + 3 mu) / (1 - mu) exactly (1 without friction).
#include "network_builders.hpp"
#include "quasigran/io/state_io.hpp"
#include "quasigran/statics/capacity.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <string>

using namespace qg;
using namespace qg::statics;

namespace {

void expect_fcc_capacity(double mu) {
  const Network net = test::make_network(test::fcc(2), mu, StrainDofs::None);
  RigidCapacity cap;
  const CapacityResult& r = cap.solve(net);
  ASSERT_EQ(r.info.status, Status::Success) << r.info.message;
  const double exact = (1 + 3 * mu) / (1 - mu);
  EXPECT_NEAR(r.q_over_p, exact, 1e-6 * exact) << "mu " << mu;
  EXPECT_GE(r.upper_bound, exact - 1e-9);
  EXPECT_NEAR(r.upper_bound, exact, 1e-6 * exact);
  EXPECT_LT(r.force_residual, 1e-8);
  EXPECT_EQ(r.cone_violation, 0.0);
  EXPECT_EQ(r.sign_violation, 0.0);
  // At the optimum the (0, 1, +-1) contacts open: 2 of the 6 per grain.
  EXPECT_EQ(r.opening_critical, 2 * 32);
  if (mu > 0) {
    EXPECT_EQ(r.sliding_critical, 4 * 32);
  }
}

// The capacity of a shipped state (path under data/), with default settings.
CapacityResult capacity_of_shipped(const std::string& relative) {
  const State s = read_state(std::string(QG_DATA_DIR) + "/" + relative);
  RigidCapacity cap;
  return cap.solve(extract_network(s));
}

}  // namespace

TEST(Capacity, FccFrictionless) { expect_fcc_capacity(0.0); }
TEST(Capacity, FccFrictional) { expect_fcc_capacity(0.3); }

TEST(Capacity, SimpleCubicIsUnbounded) {
  // Every x-row carries its own axial force: no deviator is too large. Ipopt must reach the
  // q/P = 1e3 cap and the result say so (Unbounded), never certify a finite value or fail.
  // The interior point creeps towards the cap (q/P ~850 after 500 iterations): the limit is the
  // command line's default, 3000.
  const Network net = test::make_network(test::simple_cubic(3), 0.3, StrainDofs::None);
  CapacitySettings cs;
  cs.max_iter = 3000;
  RigidCapacity cap(cs);
  const CapacityResult& r = cap.solve(net);
  ASSERT_EQ(r.info.status, Status::Unbounded)
      << to_string(r.info.status) << ": " << r.info.message << ", q/P " << r.q_over_p << " after " << r.info.iterations;
  EXPECT_GE(r.q_over_p, 1e3 * (1 - 1e-6));
  EXPECT_FALSE(std::isfinite(r.upper_bound));
}

TEST(Capacity, PackingIsCertified) {
  // A 250-grain packing: the smallest shipped frictional packing, so that the test stays short.
  const CapacityResult r = capacity_of_shipped("packings/mu03-250.state");
  ASSERT_EQ(r.info.status, Status::Success) << r.info.message;
  EXPECT_GT(r.q_over_p, 0.2);
  EXPECT_LT(r.force_residual, 1e-10);
  EXPECT_LT(r.torque_residual, 1e-10);
  EXPECT_EQ(r.cone_violation, 0.0);
  EXPECT_LE(r.q_over_p, r.upper_bound + 1e-9);
  EXPECT_LT(r.upper_bound - r.q_over_p, 1e-5 * r.q_over_p);  // measured: 0.24567548 vs 0.24567549
}

// Progress: Ipopt's intermediate callback reports every iteration (0 included), the last one
// the iteration count of the result; the run with reports gives the same certified value.
TEST(Capacity, ReportsEveryIpoptIteration) {
  const Network net = test::make_network(test::fcc(2), 0.3, StrainDofs::None);
  std::vector<Progress> reports;
  CapacitySettings cs;
  cs.progress = [&](const Progress& p) { reports.push_back(p); };
  RigidCapacity cap(cs);
  const CapacityResult& r = cap.solve(net);
  ASSERT_EQ(r.info.status, Status::Success) << r.info.message;
  ASSERT_EQ(reports.size(), static_cast<std::size_t>(r.info.iterations) + 1);
  for (std::size_t k = 0; k < reports.size(); ++k) {
    EXPECT_EQ(reports[k].done, static_cast<long>(k));
    EXPECT_EQ(reports[k].total, cs.max_iter);
  }
  EXPECT_NEAR(reports.back().value, r.q_over_p, 1e-6 * r.q_over_p);
  RigidCapacity silent;
  EXPECT_EQ(silent.solve(net).q_over_p, r.q_over_p);
}

// The shipped C state at 1 MPa has contacts at their Coulomb limit. Ipopt meets the cone
// mu^2 fn^2 - |ft|^2 >= 0 only to ~1e-10, so contacts that open at the optimum (fn ~ 1e-8 P d^2)
// leave their cones by |ft| ~ 1e-5, and pulling them back towards the stored forces (one of them
// at its limit) needs theta ~ 1: the certificate was rejected with the stored forces' own
// equilibrium error (9e-5 P d^2) and q/P ~ 0. Projected and rebalanced instead, the optimum is
// certified. Its value lies under the dual bound 0.77228 that Ipopt gave with
// nlp_scaling_method none (37 iterations, q/P 0.76884): measured 0.769419 with two threads,
// 0.769325 with one (Ipopt's path there depends on the linear algebra's round-off), 2026-12-25.
TEST(Capacity, ContactsOpeningAtTheOptimumAreCertified) {
  const CapacityResult r = capacity_of_shipped("states/C-1-1e+06.state");
  ASSERT_EQ(r.info.status, Status::Success) << r.info.message;
  EXPECT_GT(r.q_over_p, 0.76);
  EXPECT_LT(r.q_over_p, 0.77228);
  EXPECT_LT(r.force_residual, 1e-6);
  EXPECT_LT(r.torque_residual, 1e-6);
  EXPECT_LT(r.stress_residual, 1e-9);
  EXPECT_EQ(r.cone_violation, 0.0);
  EXPECT_EQ(r.sign_violation, 0.0);
  EXPECT_GT(r.opening_critical, 0);
}
