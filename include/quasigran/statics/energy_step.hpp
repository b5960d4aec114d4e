#pragma once
// An increment of the fixed network found by Ipopt as a minimum of its incremental energy: the
// Ipopt-based complementarity step of the static path (docs/static-solver.md, "Crossing a snap").
//
// Across a snap-through the return-mapping Newton of incremental.cpp finds no equilibrium near
// the last one. This step looks for one further away, as a minimizer: at fixed axial strain,
// with the lateral stresses held at P, the grains' displacements u, rotations theta and the two
// lateral strains minimize
//     Phi = sum_c E_N(h_c) + sum_c psi_c(e_c) + P V,
// E_N the Hertz energy (8/15) E* sqrt(R*) h^(5/2) of the exact deflection, and psi_c the
// elastic-perfectly-plastic energy of the tangential spring at a fixed Coulomb threshold
// tau_c = mu FN_c (the Tresca problem, convex in the spring's extension e_c):
//     psi = KT |e|^2 / 2 if KT |e| <= tau, else tau |e| - tau^2 / (2 KT),
// with e_c = -FT_c / KT_c (the force carried from the last state) plus the relative tangential
// displacement of the contact point (the last state's contact frame; KT fixed there). This is
// the Coulomb increment with the slip eliminated: minimizing KT |e - p|^2 / 2 + tau |p| over the
// slip p gives psi. The thresholds follow the normal forces by fixed-point iteration (the
// Tresca problem re-solved with tau = mu FN of its last minimizer, warm-started) until they
// move by less than threshold_tolerance (scaled by a^2 P). Ipopt (exact Hessian, its filter
// line search and inertia correction through the indefinite geometric terms) solves each one.
//
// The minimizer is a predictor: the static path brings it to the exact law's equilibrium by
// Newton at zero further strain and verifies it like any increment. The contacts of the network
// are never created: an opened contact carries nothing.
#include "quasigran/core/solver_info.hpp"
#include "quasigran/core/state.hpp"
#include "quasigran/statics/network.hpp"

#include <vector>

namespace qg::statics {

struct EnergyStepSettings {
  double tolerance = 1e-9;            // Ipopt's tol: max scaled gradient (force / a^2 P, torque / a^3 P, stress / P)
  int max_iterations = 100;           // Ipopt iterations per round
  int max_threshold_updates = 60;     // proximal / threshold rounds (each one Ipopt solve)
  // Each round minimizes Phi + rho/2 |x - x_last|^2 (scaled variables), rho = w x the mean
  // contact stiffness KN / (P a): without it Ipopt's Newton steps run along the network's soft
  // modes (sliding contacts, weak coordination) and its line search stalls. w starts at
  // proximal_weight, grows 10x where a round fails (up to max_proximal_weight) and falls 10x
  // after a round of at most 5 iterations (down to min_proximal_weight), as Levenberg-Marquardt
  // damping does. The rounds end when the thresholds have converged and Phi's own gradient is
  // below gradient_tolerance.
  double proximal_weight = 1e-3;
  double min_proximal_weight = 1e-5;
  double max_proximal_weight = 10;
  double gradient_tolerance = 1e-5;  // a fifth of the MD relaxation's force tolerance: Newton finishes
  double threshold_tolerance = 1e-5;  // max change of tau between two rounds, / a^2 P (as the gradient)
  int print_level = 0;                // Ipopt's own output on stdout (0: none; for diagnosis programs only)
};

struct EnergyStepResult {
  // Success: a minimizer with converged thresholds; NotConverged / BudgetExhausted otherwise
  // (the state then holds the last minimizer, for diagnosis).
  SolverInfo info;
  State state;                 // grains moved, cell strained, the network's contacts (h, fn, ft, sliding)
  int threshold_updates = 0;   // Tresca problems solved
  double threshold_change = 0; // last change of tau, / a^2 P
  double gradient = 0;         // last max |dPhi/dx| without the proximal term (scaled)
  double energy_drop = 0;      // Phi(start) - Phi(minimizer), / a^3 P
};

// From `base` (positions, cell and the network's contacts in equilibrium), the axial strain e1
// (compression positive) applied affinely, the minimizer of Phi. `net` is the network of `base`,
// `ft_start` / `n_start` / `kt_start` the tangential history of each of its contacts (carried
// force, its frame normal, KT), `P` the lateral stress and `a` the length scale.
EnergyStepResult minimize_increment(const State& base, const Network& net, const std::vector<Vec3>& ft_start,
                                    const std::vector<Vec3>& n_start, const std::vector<double>& kt_start,
                                    double e1, double P, double a, const EnergyStepSettings& settings = {});

}  // namespace qg::statics
