#pragma once
// Checks shared by the static-path tests (test_statics_path.cpp, test_statics_amg.cpp).
#include "quasigran/statics/incremental.hpp"

#include <gtest/gtest.h>

#include <cstddef>

namespace qg::test {

// Every record from `from` on passed the path's independent check: residual below
// `residual_bound`, forces inside the Coulomb cone, no slip against its friction force.
inline void expect_verified(const statics::PathResult& r, double residual_bound, std::size_t from = 0) {
  for (std::size_t k = from; k < r.records.size(); ++k) {
    const statics::IncrementRecord& x = r.records[k];
    EXPECT_LT(x.residual, residual_bound) << "increment " << k;
    EXPECT_LE(x.coulomb_excess, 1e-9) << "increment " << k;
    EXPECT_GE(x.min_slip_work, -1e-12) << "increment " << k;
  }
}

}  // namespace qg::test
