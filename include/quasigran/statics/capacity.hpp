#pragma once
// Rigid-limit capacity of a fixed contact network (SPEC §6): the largest deviator q/P it can carry
// with rigid grains,
//   max t  s.t.  grain force and torque balance,  sigma_11 = P (1 + t),  sigma_22 = sigma_33 = P,
//               fn >= 0,  |ft| <= mu fn  at every force-carrying contact (every contact that
//               carries force in the state, whatever its status; frictionless: fn >= 0 only),
// sigma = (1/V) sum f (x) r on the state's geometry (the shear stresses are free: the cell is
// orthorhombic). Solved by Ipopt (MUMPS) with the cone written as mu^2 fn^2 - |ft|^2 >= 0,
// fn >= 0. Nothing Ipopt reports is trusted:
// - the primal certificate (the force state) is Ipopt's forces brought inside every cone (pulled
//   towards the stored forces, or projected and rebalanced), checked by a direct loop over the
//   contacts (net force and torque on every grain, the stress tensor, the cones), not with the
//   matrix Ipopt saw;
// - a dual certificate is built from Ipopt's equality multipliers (a virtual motion: grain
//   velocities and axial/lateral strain rates), repaired into exact dual feasibility by adding
//   an isotropic extension rate, which gives a rigorous upper bound on t (weak duality):
//   lower_bound <= t* <= upper_bound.
#include "quasigran/core/progress.hpp"
#include "quasigran/core/solver_info.hpp"
#include "quasigran/statics/network.hpp"

#include <atomic>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

namespace qg::statics {

struct CapacitySettings {
  double pressure = 0;        // lateral stress P; <= 0: the state's mean stress trace(sigma)/3
  double tol = 1e-8;          // Ipopt tol (scaled problem: forces in P d^2, lengths in d)
  int max_iter = 500;
  int print_level = 0;        // Ipopt's print_level
  double certificate_tol = 1e-5;  // accepted residuals (relative, see CapacityResult)
  double critical_tol = 1e-4;     // |ft| >= (1 - tol) mu fn, or fn <= tol <fn>: critical
  // Called after every Ipopt iteration: stage "ipopt", done = the iteration, total = max_iter,
  // value = the iterate's q/P (not yet feasible before convergence). Empty: no reports.
  ProgressCallback progress;
  // Polled after every Ipopt iteration: raised, Ipopt stops and the result is Status::Stopped
  // (its last iterate, uncertified).
  const std::atomic<bool>* stop_requested = nullptr;
};

struct CriticalContact {
  int state_index = -1;
  bool opening = false;  // fn ~ 0 (else: at the Coulomb limit)
};

struct CapacityResult {
  // Success (both certificates accepted); Unbounded (q/P reached the bound 1e3: the network
  // carries any deviator); BudgetExhausted (Ipopt's max_iter); NotConverged or NumericalIssue
  // (Ipopt failed otherwise; no point returned); Rejected (a certificate check refused Ipopt's
  // answer). message: Ipopt's status, or what the check rejected; on Success, also when there is
  // no dual bound or the bounds are more than 1e-4 max(1, q/P) apart. iterations: Ipopt's.
  SolverInfo info;
  double pressure = 0;
  double q_over_p = 0;          // the verified primal value (lower bound)
  double upper_bound = 0;       // from the repaired dual certificate (inf when none)
  // Primal checks: max |net force| / (P d^2), max |net torque| / (P d^3), stress error / P,
  // max (|ft| - mu fn)^+ / <fn>, max (-fn)^+ / <fn>.
  double force_residual = 0, torque_residual = 0, stress_residual = 0, cone_violation = 0, sign_violation = 0;
  double dual_repair = 0;       // isotropic extension rate added to make the dual feasible
  std::vector<double> fn, ft1, ft2;  // per network contact (0 for open ones), physical units
  std::vector<CriticalContact> critical;
  int sliding_critical = 0, opening_critical = 0;
};
// The JSON "status" of a capacity result: "success", "unbounded", "certificate rejected", or
// "solver failed" (budget exhausted, not converged, numerical issue).
const char* capacity_status(Status s);
nlohmann::json to_json(const CapacityResult& r, bool with_contacts);

// OSQP-like: settings in, result out.
class RigidCapacity {
 public:
  explicit RigidCapacity(const CapacitySettings& s = {}) : settings_(s) {}
  const CapacityResult& solve(const Network& net);
  const CapacityResult& result() const { return result_; }

 private:
  CapacitySettings settings_;
  CapacityResult result_;
};

}  // namespace qg::statics
