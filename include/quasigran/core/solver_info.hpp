#pragma once
// The one result convention of every solver in the library (after OSQP's settings / result /
// info and Eigen's compute() / info()):
//   - a Settings struct with its defaults;
//   - a result (the physics: forces, moduli, a path's records, ...);
//   - a SolverInfo: how the solver ended (a Status shared by every solver), a message saying
//     why in words, the iterations it took and its wall time.
// Solvers shaped like Eigen's (compute(), then info()) return `const SolverInfo&` from info();
// function-style solvers (a call that returns a result) carry `SolverInfo info` in the result.
// Bad input that makes a call meaningless (an unreadable option, a state out of equilibrium
// where one is required) is still a qg::Error thrown before the solver starts; the Status
// describes how a solver that started ended.
// A solver's physical outcome, where it has several (a static path's PathEnd, a triaxial test's
// TriaxialEnd), stays in its result beside the Info and maps to a Status.
#include <string>

namespace qg {

enum class Status {
  Success,          // the solver did what it was asked (converged, reached its target)
  NotComputed,      // compute() has not been called (the initial Info of compute()/info() solvers)
  Stopped,          // the stop flag (std::atomic<bool>) was raised: the result is partial
  BudgetExhausted,  // an iteration / step / increment budget ran out before the target
  NotConverged,     // the iteration ended without meeting its tolerance (Newton, Ipopt)
  NumericalIssue,   // a factorization failed, a matrix was singular, a residual is too large
  Rejected,         // an independent check refused the result (a certificate, the equilibrium
                    // verification, the triaxial test's "sample held" check)
  Unbounded,        // the optimum is unbounded (capacity: the network carries any deviator)
  InvalidInput,     // the solver refused its input (sizes that do not match)
};

// Lower case, spaces: "success", "not computed", "stopped", "budget exhausted", "not converged",
// "numerical issue", "rejected", "unbounded", "invalid input".
const char* to_string(Status s);

struct SolverInfo {
  Status status = Status::NotComputed;
  std::string message;  // why, in words; never empty once a solver has set the Info
  long iterations = 0;  // the solver's own unit (Newton increments, MD steps, Ipopt or CG iterations)
  double seconds = 0;   // wall time of the call
  bool ok() const { return status == Status::Success; }
};

}  // namespace qg
