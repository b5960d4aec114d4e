#include "quasigran/core/solver_info.hpp"

namespace qg {

const char* to_string(Status s) {
  switch (s) {
    case Status::Success: return "success";
    case Status::NotComputed: return "not computed";
    case Status::Stopped: return "stopped";
    case Status::BudgetExhausted: return "budget exhausted";
    case Status::NotConverged: return "not converged";
    case Status::NumericalIssue: return "numerical issue";
    case Status::Rejected: return "rejected";
    case Status::Unbounded: return "unbounded";
    case Status::InvalidInput: return "invalid input";
  }
  return "?";
}

}  // namespace qg
