// The incremental solver's linear algebra: GMRES, the fixed-pattern tangent assembly (against the
// sparse-product assembly that the finite-difference tests validate), and the Newton rate it gives
// on a real packing (a wrong Jacobian term shows as linear convergence, as dKT/dh once did).
#include "quasigran/io/state_io.hpp"
#include "quasigran/statics/incremental.hpp"
#include "quasigran/statics/stiffness.hpp"
#include "quasigran/statics/tangent.hpp"

#include <gtest/gtest.h>

#include <random>

using namespace qg;
using namespace qg::statics;

namespace {

std::string state_path(const std::string& name) { return std::string(QG_DATA_DIR) + "/states/" + name; }

// A network of a shipped packing with a third of its contacts sliding (ft at the Coulomb limit)
// and a few open, so that every block kind is assembled.
Network mixed_network() {
  const State s = read_state(state_path("A-1-100000.state"));
  NetworkSettings ns;
  ns.strains = StrainDofs::Diagonal;
  ns.all_sticking = false;
  Network net = extract_network(s, ns);
  for (std::size_t k = 0; k < net.contacts.size(); ++k) {
    NetworkContact& c = net.contacts[k];
    if (k % 3 == 1) {
      c.status = ContactStatus::Sliding;
      const Vec3 t = c.ft.norm() > 0 ? Vec3(c.ft.normalized()) : c.t1;
      c.ft = net.material.mu * c.fn * t;
    } else if (k % 97 == 5) {
      c.status = ContactStatus::Open;
    }
  }
  net.assign_rows();
  return net;
}

double max_abs_diff(const SparseMatrix& a, const SparseMatrix& b) {
  const SparseMatrix d = a - b;
  double m = 0;
  for (int k = 0; k < d.outerSize(); ++k)
    for (SparseMatrix::InnerIterator it(d, k); it; ++it) m = std::max(m, std::abs(it.value()));
  return m;
}

double max_abs(const SparseMatrix& a) {
  double m = 0;
  for (int k = 0; k < a.outerSize(); ++k)
    for (SparseMatrix::InnerIterator it(a, k); it; ++it) m = std::max(m, std::abs(it.value()));
  return m;
}

}  // namespace

TEST(StaticsTangent, GmresSolvesANonsymmetricSystemToItsTolerance) {
  // A convection-diffusion-like tridiagonal system, preconditioned by its diagonal.
  const int n = 200;
  Eigen::MatrixXd A = Eigen::MatrixXd::Zero(n, n);
  for (int i = 0; i < n; ++i) {
    A(i, i) = 4 + 0.01 * i;
    if (i > 0) A(i, i - 1) = -1.5;
    if (i + 1 < n) A(i, i + 1) = -0.5;
  }
  std::mt19937 rng(3);
  std::uniform_real_distribution<double> u(-1, 1);
  Eigen::VectorXd b(n);
  for (int i = 0; i < n; ++i) b[i] = u(rng);
  const Eigen::VectorXd diag = A.diagonal();
  auto apply_a = [&](const Eigen::VectorXd& v) -> Eigen::VectorXd { return A * v; };
  auto apply_m = [&](const Eigen::VectorXd& v) -> Eigen::VectorXd { return v.cwiseQuotient(diag); };
  for (int restart : {5, 60}) {  // with restarts and without
    Eigen::VectorXd x;
    const LinearSolveInfo info = gmres_solve(apply_a, apply_m, b, x, 1e-10, restart, 500);
    ASSERT_TRUE(info.converged) << "restart " << restart;
    EXPECT_LT((A * x - b).norm() / b.norm(), 1e-10);
    EXPECT_LT((x - A.partialPivLu().solve(b)).norm() / x.norm(), 1e-8);
    EXPECT_LT(info.iterations, restart == 60 ? 60 : 500);
  }
  // A budget too small is reported, not passed off as a solution.
  Eigen::VectorXd x;
  const LinearSolveInfo info = gmres_solve(apply_a, [](const Eigen::VectorXd& v) { return v; }, b, x, 1e-14, 3, 3);
  EXPECT_FALSE(info.converged);
  EXPECT_GT(info.relative_residual, 1e-14);
}

TEST(StaticsTangent, FixedPatternAssemblyEqualsTheSparseProductAssembly) {
  const Network net = mixed_network();
  ASSERT_GT(net.count(ContactStatus::Sliding), 100u);
  ASSERT_GT(net.count(ContactStatus::Open), 5u);
  const TangentAssembler assembler(net);
  const Vec3 sigma(1.2e5, 1e5, 1e5);
  SparseMatrix exact, approx;
  assembler.assemble(net, {}, sigma, 0.0, -1, exact, approx);

  StiffnessSettings ks;
  ks.geometric = true;
  SparseMatrix ref_exact = assemble_stiffness(net, ks).K;
  ks.geometric = false;
  ks.symmetric_sliding = true;
  SparseMatrix ref_approx = assemble_stiffness(net, ks).K;
  const DofLayout& d = net.dofs;
  std::vector<Eigen::Triplet<double>> vol, vol_diag;
  for (int k = 0; k < 3; ++k)
    for (int l = 0; l < 3; ++l) {
      vol.emplace_back(d.strain(k), d.strain(l), net.volume * sigma[k]);
      if (k == l) vol_diag.emplace_back(d.strain(k), d.strain(l), net.volume * sigma[k]);
    }
  SparseMatrix V(d.size(), d.size()), Vd(d.size(), d.size());
  V.setFromTriplets(vol.begin(), vol.end());
  Vd.setFromTriplets(vol_diag.begin(), vol_diag.end());
  ref_exact += V;
  ref_approx += Vd;
  const double scale = max_abs(ref_exact);
  EXPECT_LT(max_abs_diff(exact, ref_exact) / scale, 1e-13);
  EXPECT_LT(max_abs_diff(approx, ref_approx) / scale, 1e-13);
  // approx is the symmetric part without the sliding coupling and K_geo.
  EXPECT_LT(max_abs_diff(approx, SparseMatrix(approx.transpose())) / scale, 1e-15);
  EXPECT_GT(max_abs_diff(exact, SparseMatrix(exact.transpose())) / scale, 1e-3);

  // A prescribed strain gives an identity row and column, nothing else changes.
  SparseMatrix fe, fa;
  assembler.assemble(net, {}, sigma, 0.0, 0, fe, fa);
  const int e0 = d.strain(0);
  for (int col = 0; col < fe.outerSize(); ++col)
    for (SparseMatrix::InnerIterator it(fe, col); it; ++it)
      if (it.row() == e0 || it.col() == e0) {
        EXPECT_EQ(it.value(), it.row() == it.col() ? 1.0 : 0.0);
      }
}

// The continuation's rejected step keeps the point and changes the damping: redamp gives the
// matrices assemble() gives with that damping, bit for bit, with and without a prescribed strain.
TEST(StaticsTangent, RedampingEqualsAssemblingWithTheNewDamping) {
  const Network net = mixed_network();
  const TangentAssembler assembler(net);
  const Vec3 sigma(1.2e5, 1e5, 1e5);
  for (int fixed : {-1, 0}) {
    SparseMatrix exact, approx, ref_exact, ref_approx;
    std::pair<Eigen::VectorXd, Eigen::VectorXd> undamped;
    assembler.assemble(net, {}, sigma, 1e-10, fixed, exact, approx, 4.0, {}, &undamped);
    for (double damping : {16.0, 0.0, 0.25}) {
      assembler.redamp(undamped, damping, fixed, exact, approx);
      assembler.assemble(net, {}, sigma, 1e-10, fixed, ref_exact, ref_approx, damping);
      EXPECT_EQ(max_abs_diff(exact, ref_exact), 0.0) << damping << ", fixed strain " << fixed;
      EXPECT_EQ(max_abs_diff(approx, ref_approx), 0.0) << damping << ", fixed strain " << fixed;
    }
  }
}

namespace {

// GMRES with the given preconditioner against a dense LU of the consistent tangent; `used`: the
// one Auto must resolve to with that threshold.
void check_against_direct_solve(Preconditioner preconditioner, Preconditioner used,
                                double amg_above = TangentSolverSettings{}.amg_above_factor_nonzeros) {
  const Network net = mixed_network();
  const TangentAssembler assembler(net);
  SparseMatrix exact, approx;
  assembler.assemble(net, {}, Vec3(1.1e5, 1e5, 1e5), 1e-10, -1, exact, approx);
  const DofLayout& d = net.dofs;
  Eigen::VectorXd b = Eigen::VectorXd::Zero(d.size());
  b[d.strain(0)] = 0.01 * net.volume * 1e5;  // a stress increment on axis 1
  Eigen::VectorXd scale = Eigen::VectorXd::Ones(d.size());
  TangentSolverSettings ts;
  ts.tolerance = 1e-10;
  ts.max_iterations = 400;
  ts.restart = 200;
  ts.preconditioner = preconditioner;
  ts.amg_above_factor_nonzeros = amg_above;
  TangentSolver solver(assembler.pattern(), scale, ts, d);
  EXPECT_EQ(solver.preconditioner(), used);
  Eigen::VectorXd x;
  const LinearSolveInfo info = solver.solve(exact, approx, b, x);
  ASSERT_TRUE(info.converged) << info.relative_residual;
  EXPECT_TRUE(info.refactored);
  EXPECT_EQ(solver.factorizations(), 1);  // one factor, or one AMG hierarchy
  // CHOLMOD's analysis exists unless AMG was asked for (with Auto it is what chose).
  EXPECT_EQ(solver.analysis().factor_nonzeros > 0, preconditioner != Preconditioner::Amg);
  EXPECT_LT((exact * x - b).norm() / b.norm(), 1e-9);
  // The strain response against a dense LU of the same matrix (the grain block's null modes aside).
  const Eigen::VectorXd xd = Eigen::MatrixXd(exact).partialPivLu().solve(b);
  EXPECT_NEAR(x[d.strain(0)], xd[d.strain(0)], 1e-7 * std::abs(xd[d.strain(0)]));
  EXPECT_NEAR(x[d.strain(1)], xd[d.strain(1)], 1e-7 * std::abs(xd[d.strain(0)]));
}

}  // namespace

TEST(StaticsTangent, TheSolverMatchesADirectSolveOfTheConsistentTangent) {
  check_against_direct_solve(Preconditioner::Cholmod, Preconditioner::Cholmod);
}

// The same with one BoomerAMG V-cycle as the preconditioner (amg.hpp), sliding contacts included.
TEST(StaticsTangent, TheAmgPreconditionedSolverMatchesADirectSolve) {
  if (!amg_available()) GTEST_SKIP() << "built without hypre";
  check_against_direct_solve(Preconditioner::Amg, Preconditioner::Amg);
}

// A factor predicted larger than the memory allowed is refused with a message naming the way out
// (before this, the 256 000-grain tangent, past CHOLMOD's 32-bit indices, crashed in Eigen's
// factorize()); Auto takes AMG there whatever the threshold.
TEST(StaticsTangent, AFactorThatCannotFitIsRefusedOrLeftToAmg) {
  const Network net = mixed_network();
  const TangentAssembler assembler(net);
  const Eigen::VectorXd scale = Eigen::VectorXd::Ones(net.dofs.size());
  TangentSolverSettings ts;
  ts.factor_memory_limit = 1.0;  // bytes
  try {
    TangentSolver solver(assembler.pattern(), scale, ts, net.dofs);
    ADD_FAILURE() << "a factor over the memory limit was accepted";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("CHOLMOD cannot factor this tangent"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("--preconditioner"), std::string::npos) << e.what();
  }
  if (!amg_available()) GTEST_SKIP() << "built without hypre";
  ts.preconditioner = Preconditioner::Auto;
  ts.amg_above_factor_nonzeros = 1e30;
  const TangentSolver solver(assembler.pattern(), scale, ts, net.dofs);
  EXPECT_EQ(solver.preconditioner(), Preconditioner::Amg);
}

// Auto keeps the factor where CHOLMOD predicts it small (every network this size) and takes AMG
// where the predicted nnz(L) passes the threshold (here 0: any network); either solves it.
TEST(StaticsTangent, AutoTakesAmgOnlyWhereTheFactorWouldBeLarge) {
  check_against_direct_solve(Preconditioner::Auto, Preconditioner::Cholmod);
  if (!amg_available()) GTEST_SKIP() << "built without hypre";
  check_against_direct_solve(Preconditioner::Auto, Preconditioner::Amg, 0.0);
}

// On A-1-100000 with friction, status changes and a predictor, Newton with the consistent
// tangent gains about three digits per iteration: from the load step's 5e-2 to 1e-9 in 4-5
// iterations, with a single factorization reused for all increments at this small load.
TEST(StaticsTangent, NewtonConvergesFastOnAPackingWithOneFactorization) {
  const State s = read_state(state_path("A-1-100000.state"));
  PathSettings set;
  set.q_max = 0.2;
  set.dq = 0.05;
  const PathResult r = StaticPath(set).run(s);
  ASSERT_EQ(r.end, PathEnd::ReachedQmax) << r.info.message;
  ASSERT_EQ(r.records.size(), 5u);
  int total = 0;
  for (std::size_t k = 1; k < r.records.size(); ++k) {
    EXPECT_LE(r.records[k].iterations, 6) << "increment " << k;
    EXPECT_EQ(r.records[k].halvings, 0);
    total += r.records[k].iterations;
  }
  // Measured: 4, 4, 5, 4 (17); without the dKT/dh term of the Jacobian 5, 5, 6, 5 (21).
  EXPECT_LE(total, 19);
  EXPECT_GT(r.records.back().n_sliding, 50);
  EXPECT_LE(r.factorizations, 2);
  EXPECT_EQ(r.lu_solves, 0);
  std::printf("q/P 0.2 in 4 increments: %d factorizations, %d GMRES iterations, %.2f s\n", r.factorizations,
              r.gmres_iterations, r.seconds);
}

// Strain control on A-1-100000 into the sliding-dominated part of the curve (q/P ~ 0.9, a third of
// the contacts sliding): at q/P ~ 0.92 a grain whose rotation is held only by sliding contacts and
// weak sticking ones gives the tangent a near-zero mode; Newton's line search stalls there at
// every increment size (measured: "no equilibrium" at increment 57, q/P 0.923, residual 1.4e-5
// after 8 halvings). The pseudo-transient continuation converges through it.
TEST(StaticsTangent, ContinuationConvergesWhereNewtonStallsOnASoftMode) {
  const State s = read_state(state_path("A-1-100000.state"));
  PathSettings set;
  set.control = PathControl::Strain;
  set.deps = 5e-6;
  set.q_max = 10;
  set.max_increments = 62;
  set.certify_failure = false;
  set.relax_steps = 0;  // the Newton solver alone (MD relaxation would cross the stall instead)
  const PathResult r = StaticPath(set).run(s);
  EXPECT_EQ(r.end, PathEnd::MaxIncrements) << r.info.message;
  ASSERT_EQ(r.records.size(), 63u);
  for (const auto& x : r.records) EXPECT_LT(x.residual, 1e-4);
  EXPECT_GT(r.records.back().q_over_P, 0.93);
  EXPECT_GT(r.records.back().n_sliding, 500);
  EXPECT_GT(r.continuation_iterations, 0);  // it was needed, not just allowed

  set.continuation_iterations = 0;  // Newton alone, same halvings: stops where it did before (57)
  const PathResult n = StaticPath(set).run(s);
  EXPECT_EQ(n.end, PathEnd::NoEquilibrium) << n.info.message;
  EXPECT_EQ(n.continuation_iterations, 0);
  EXPECT_GE(n.records.size(), 50u);
  EXPECT_LE(n.records.size(), 60u);
}

// The Newton tangent is the derivative of the residual the path solves, with the law in one step
// (the closed form) and in sub-steps (forward derivatives through them, lanes::Dual): central
// differences of the residual along random directions, from a shipped A state (no tangential
// force yet) and a C state (tangential forces at and below the Coulomb limit), over an increment
// that sets many contacts sliding. The one-step closed form used for sub-steps (as until
// 2026-12-25) misses the sub-steps' dependence and fails the same check.
TEST(StaticsTangent, TheIncrementTangentIsTheDerivativeOfTheSubSteppedLaw) {
  for (const char* name : {"A-1-100000.state", "C-1-100000.state"}) {
    const State s = read_state(state_path(name));
    for (int m : {1, 4}) {
      const TangentCheck c = check_increment_tangent(s, m, 2e-4, 1e-6, 7);
      std::printf("%s, %d law step(s): relative error %.2e, %d of %d contacts sliding\n", name, m,
                  c.max_relative_error, c.sliding, c.contacts);
      EXPECT_GT(c.sliding, c.contacts / 4) << name;
      // Measured: 3e-7 through the sub-steps (the differences' round-off); 6e-5 for the closed
      // form, which leaves out a term of the order of the increment (a Newton rate of 6e-5, below
      // GMRES's own 1e-4).
      EXPECT_LT(c.max_relative_error, m == 1 ? 1e-3 : 1e-5) << name << ", " << m << " law step(s)";
    }
    const TangentCheck old = check_increment_tangent(s, 4, 2e-4, 1e-6, 7, true);
    std::printf("%s, 4 law steps, one-step closed form: relative error %.2e\n", name, old.max_relative_error);
    EXPECT_GT(old.max_relative_error, 1e-2) << name;  // measured 3e-2
  }
}
