// The AMG preconditioner of the static path's GMRES (amg.hpp, PathSettings::amg): the same path
// as with the CHOLMOD factor (the tangent-level check: test_statics_tangent.cpp).
#include "path_checks.hpp"
#include "quasigran/io/state_io.hpp"
#include "quasigran/statics/amg.hpp"
#include "quasigran/statics/incremental.hpp"
#include "quasigran/statics/tangent.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <string>

using namespace qg;
using namespace qg::statics;
using qg::test::expect_verified;

namespace {

std::string state_path(const std::string& name) { return std::string(QG_DATA_DIR) + "/states/" + name; }

}  // namespace

TEST(StaticsAmg, ThePathGivesTheSameIncrementsAsWithTheCholmodFactor) {
  if (!amg_available()) GTEST_SKIP() << "built without hypre";
  const State s = read_state(state_path("A-1-100000.state"));
  PathSettings set;
  set.q_max = 0.4;
  set.dq = 0.1;
  set.preconditioner = Preconditioner::Cholmod;
  const PathResult ref = StaticPath(set).run(s);
  set.preconditioner = Preconditioner::Amg;
  const PathResult r = StaticPath(set).run(s);
  ASSERT_EQ(ref.end, PathEnd::ReachedQmax) << ref.info.message;
  ASSERT_EQ(r.end, PathEnd::ReachedQmax) << r.info.message;
  ASSERT_EQ(r.records.size(), ref.records.size());
  EXPECT_GT(r.gmres_iterations, 0);
  for (std::size_t k = 1; k < r.records.size(); ++k) {
    const IncrementRecord &x = r.records[k], &y = ref.records[k];
    EXPECT_NEAR(x.q_over_P, y.q_over_P, 1e-9) << "increment " << k;
    EXPECT_NEAR(x.eps_a, y.eps_a, 1e-6 * std::abs(y.eps_a)) << "increment " << k;
    EXPECT_NEAR(x.eps_v, y.eps_v, 1e-6 * std::abs(y.eps_a)) << "increment " << k;
  }
  expect_verified(r, set.verify_tol, 1);  // verified independently
}

// The default (Auto) keeps the CHOLMOD factor on a 500-grain network (predicted nnz(L) far below
// TangentSolverSettings::amg_above_factor_nonzeros) and says which it used.
TEST(StaticsAmg, AutoKeepsTheFactorOnASmallNetworkAndSaysSo) {
  const State s = read_state(state_path("A-1-100000.state"));
  PathSettings set;
  set.q_max = 0.1;
  set.dq = 0.1;
  ASSERT_EQ(set.preconditioner, Preconditioner::Auto);
  const PathResult r = StaticPath(set).run(s);
  ASSERT_EQ(r.end, PathEnd::ReachedQmax) << r.info.message;
  EXPECT_EQ(r.preconditioner, Preconditioner::Cholmod);
  EXPECT_GT(r.factor_nonzeros, 1e5);
  EXPECT_LT(r.factor_nonzeros, TangentSolverSettings{}.amg_above_factor_nonzeros);
}
