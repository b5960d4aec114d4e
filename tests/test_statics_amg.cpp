// The AMG preconditioner of the static path's GMRES (amg.hpp, TangentSolverSettings::preconditioner,
// PathSettings::amg): the same solutions as with the CHOLMOD factor, on a tangent and on a path.
#include "quasigran/io/state_io.hpp"
#include "quasigran/statics/amg.hpp"
#include "quasigran/statics/incremental.hpp"
#include "quasigran/statics/network.hpp"
#include "quasigran/statics/tangent.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <string>

using namespace qg;
using namespace qg::statics;

namespace {

std::string state_path(const std::string& name) { return std::string(QG_DATA_DIR) + "/states/" + name; }

}  // namespace

// A-1-100000 with its contacts' own statuses (sticking, and sliding where the state says so):
// GMRES with one V-cycle per iteration reaches 1e-10 and gives the strain response of the
// CHOLMOD-preconditioned solve.
TEST(StaticsAmg, TheSolverMatchesTheCholmodPreconditionedSolve) {
  if (!amg_available()) GTEST_SKIP() << "built without hypre";
  const State s = read_state(state_path("A-1-100000.state"));
  NetworkSettings ns;
  ns.all_sticking = false;
  const Network net = extract_network(s, ns);
  const TangentAssembler assembler(net);
  SparseMatrix exact, approx;
  assembler.assemble(net, {}, Vec3(1.1e5, 1e5, 1e5), 1e-10, -1, exact, approx);
  const DofLayout& d = net.dofs;
  Eigen::VectorXd b = Eigen::VectorXd::Zero(d.size());
  b[d.strain(0)] = 0.01 * net.volume * 1e5;  // a stress increment on axis 1
  // The path's scaling: force / a^2 P, torque / a^3 P, stress / P (a: mean diameter, P = 1e5).
  const double a = net.mean_diameter, P = 1e5;
  Eigen::VectorXd scale(d.size());
  scale.head(3 * d.active).setConstant(1 / (a * a * P));
  scale.segment(3 * d.active, 3 * d.active).setConstant(1 / (a * a * a * P));
  scale.tail(d.strains).setConstant(1 / (net.volume * P));
  TangentSolverSettings ts;
  ts.tolerance = 1e-10;
  ts.restart = 200;
  Eigen::VectorXd x_chol, x_amg;
  TangentSolver chol(assembler.pattern(), scale, ts, d);
  const LinearSolveInfo ic = chol.solve(exact, approx, b, x_chol);
  ts.preconditioner = Preconditioner::Amg;
  TangentSolver amg(assembler.pattern(), scale, ts, d);
  const LinearSolveInfo ia = amg.solve(exact, approx, b, x_amg);
  ASSERT_TRUE(ic.converged) << ic.relative_residual << " after " << ic.iterations;
  ASSERT_TRUE(ia.converged) << ia.relative_residual << " after " << ia.iterations;
  EXPECT_GT(chol.analysis().factor_nonzeros, 0);
  EXPECT_EQ(amg.analysis().factor_nonzeros, 0);  // no CHOLMOD factor behind the AMG solve
  EXPECT_EQ(amg.factorizations(), 1);            // one hierarchy
  EXPECT_LT(ia.iterations, 200);
  EXPECT_LT(scale.cwiseProduct(exact * x_amg - b).norm() / scale.cwiseProduct(b).norm(), 1e-9);
  for (int k = 0; k < 3; ++k)
    EXPECT_NEAR(x_amg[d.strain(k)], x_chol[d.strain(k)], 1e-7 * std::abs(x_chol[d.strain(0)])) << "strain " << k;
}

TEST(StaticsAmg, ThePathGivesTheSameIncrementsAsWithTheCholmodFactor) {
  if (!amg_available()) GTEST_SKIP() << "built without hypre";
  const State s = read_state(state_path("A-1-100000.state"));
  PathSettings set;
  set.q_max = 0.4;
  set.dq = 0.1;
  const PathResult ref = StaticPath(set).run(s);
  set.amg = true;
  const PathResult r = StaticPath(set).run(s);
  ASSERT_EQ(ref.end, PathEnd::ReachedQmax) << ref.reason;
  ASSERT_EQ(r.end, PathEnd::ReachedQmax) << r.reason;
  ASSERT_EQ(r.records.size(), ref.records.size());
  EXPECT_GT(r.gmres_iterations, 0);
  for (std::size_t k = 1; k < r.records.size(); ++k) {
    const IncrementRecord &x = r.records[k], &y = ref.records[k];
    EXPECT_NEAR(x.q_over_P, y.q_over_P, 1e-9) << "increment " << k;
    EXPECT_NEAR(x.eps_a, y.eps_a, 1e-6 * std::abs(y.eps_a)) << "increment " << k;
    EXPECT_NEAR(x.eps_v, y.eps_v, 1e-6 * std::abs(y.eps_a)) << "increment " << k;
    EXPECT_LE(x.residual, set.verify_tol) << "increment " << k;  // verified independently
    EXPECT_LE(x.coulomb_excess, 1e-9) << "increment " << k;
    EXPECT_GE(x.min_slip_work, -1e-12) << "increment " << k;
  }
}
