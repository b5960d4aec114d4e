// The Ipopt energy-minimization step of the static path (energy_step.hpp): its minimizers are
// equilibria by the independent checks (qg::residuals, qg::contact_stress, the Coulomb cone),
// which holds only if its energy's gradient is the network's force balance.
#include "quasigran/analysis/packing.hpp"
#include "quasigran/io/state_io.hpp"
#include "quasigran/statics/energy_step.hpp"
#include "quasigran/statics/incremental.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <string>

using namespace qg;
using namespace qg::statics;

namespace {

struct Start {
  State s;
  Network net;
  std::vector<Vec3> ft, n;
  std::vector<double> kt;
  double P = 0, a = 0;
};

Start start_of(const std::string& name) {
  Start st;
  st.s = read_state(std::string(QG_DATA_DIR) + "/states/" + name);
  NetworkSettings ns;
  ns.strains = StrainDofs::Diagonal;
  ns.all_sticking = false;
  st.net = extract_network(st.s, ns);
  for (const NetworkContact& c : st.net.contacts) {
    st.ft.push_back(c.ft);
    st.n.push_back(c.n);
    st.kt.push_back(c.kt);
  }
  st.P = contact_stress(st.s).trace() / 3;
  st.a = st.net.mean_diameter;
  return st;
}

// The checks every accepted increment of the path passes, on the minimizer's state. Away from the
// last state the tolerance is SPEC's: the energy keeps the last state's tangent plane and lever
// arms R - h/2, the check takes the new ones (differences of order |FT| times the rotation of
// the normal, and |FT| dh), which the path's Newton finish removes.
void expect_equilibrium(const State& s, double P, double tol, double torque_tol) {
  const Residuals r = residuals(s, P);
  EXPECT_LT(r.max_force, tol);
  EXPECT_LT(r.max_torque, torque_tol);
  const Mat3 sigma = contact_stress(s);
  EXPECT_NEAR(sigma(1, 1) / P, 1.0, tol);
  EXPECT_NEAR(sigma(2, 2) / P, 1.0, tol);
  const double mu = s.material.mu;
  for (const Contact& c : s.contacts) {
    EXPECT_GE(c.fn, 0.0);
    EXPECT_LE(c.ft.norm(), mu * c.fn * (1 + 1e-9) + 1e-300);
  }
}

}  // namespace

// A state in equilibrium (to SPEC's 1e-4) is a stationary point of its own incremental energy
// at zero strain: the minimizer is next to it, and in equilibrium to Ipopt's tolerance.
TEST(EnergyStep, EquilibriumStateIsNextToItsOwnMinimizer) {
  const Start st = start_of("A-1-100000.state");
  const EnergyStepResult r = minimize_increment(st.s, st.net, st.ft, st.n, st.kt, 0.0, st.P, st.a);
  ASSERT_TRUE(r.info.ok()) << r.info.message;
  EXPECT_GE(r.energy_drop, -1e-12);
  EXPECT_LT(r.energy_drop, 1e-6);
  expect_equilibrium(r.state, st.P, 1e-6, 1e-6);
  double moved = 0;
  for (std::size_t g = 0; g < st.s.grains.size(); ++g)
    moved = std::max(moved, st.s.cell.min_image(r.state.grains.x[g] - st.s.grains.x[g]).norm());
  EXPECT_LT(moved / st.a, 1e-5);
}

// An axial strain increment: the minimizer carries more axial stress, holds the lateral ones
// at P, and lies on the static path's response (Newton with the exact law) up to the
// predictor's approximations (KT and the tangent plane of the last state, second order).
TEST(EnergyStep, AxialStrainIncrementIsAnEquilibriumOnThePath) {
  const Start st = start_of("A-1-100000.state");
  const double e1 = 2e-5;
  const EnergyStepResult r = minimize_increment(st.s, st.net, st.ft, st.n, st.kt, e1, st.P, st.a);
  ASSERT_TRUE(r.info.ok()) << r.info.message;
  EXPECT_GT(r.energy_drop, 0.0);
  expect_equilibrium(r.state, st.P, 1e-4, 1e-4);
  const double q_min = (contact_stress(r.state)(0, 0) - st.P) / st.P;

  PathSettings set;
  set.control = PathControl::Strain;
  set.deps = e1;
  set.q_max = 10;
  set.max_increments = 1;
  set.certify_failure = false;
  set.progress_seconds = 0;
  const PathResult path = StaticPath(set).run(st.s);
  ASSERT_EQ(path.records.size(), 2u) << path.info.message;
  const double q_path = path.records[1].q_over_P, q0 = path.records[0].q_over_P;
  EXPECT_GT(q_min, q0 + 0.5 * (q_path - q0));
  EXPECT_NEAR(q_min, q_path, 0.02 * (q_path - q0));
}

// The path's snap crossings by this step: StaticsPath.SnapThroughsAreCrossedByTheEnergyMinimizer...
// (test_statics_path.cpp).
