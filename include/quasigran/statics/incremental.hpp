#pragma once
// Incremental Coulomb-constrained equilibrium of a fixed contact network along a triaxial path
// (SPEC §5; method and tolerances in docs/static-solver.md).
//
// Each increment solves, for the DOF increment dq (active-grain translations and rotations, the
// three diagonal strains), the nonlinear equations
//     R(dq) = G^T f(dq) - f_ext = 0,
// where f(dq) are the contact forces that qg::update_contact (the MD law) produces when the
// grains and the cell move by dq in one step from the last accepted state: Hertz normal force at
// the new deflection, tangential force carried with the contact frame, incremented by -KT du_t,
// rescaled when KT falls, projected on the Coulomb circle (sliding), zero when the contact opens
// (a contact may close again; none is ever created). The projection makes R semismooth; it is
// solved by an inexact Newton method: the consistent tangent (sticking, sliding and open blocks,
// plus the geometric term; not symmetric) is solved by GMRES preconditioned with a CHOLMOD factor
// of its symmetric part, kept across iterations and increments (tangent.hpp), UMFPACK LU as the
// last resort; a backtracking line search. An increment that does not converge is halved, up to
// max_halvings times; then the path stops and says why.
//
// Every accepted increment is verified independently of the solver on the updated State:
// force and torque balance with qg::residuals, stresses with qg::contact_stress, FN >= 0,
// |FT| <= mu FN, sliding contacts at the limit with FT opposing the increment of tangential
// relative displacement (non-negative dissipation).
#include "quasigran/core/solver_info.hpp"
#include "quasigran/core/state.hpp"
#include "quasigran/statics/network.hpp"
#include "quasigran/statics/preconditioner.hpp"

#include <atomic>
#include <functional>
#include <string>
#include <vector>

namespace qg::statics {

enum class PathControl { Stress, Strain };

// How an axial-strain increment with no equilibrium near the last one (a snap-through) is
// crossed: MD relaxation of the network (md::relax_at_fixed_axial_strain), or Ipopt's minimizer
// of the network's incremental energy (energy_step.hpp), MD relaxation where the minimizer fails.
// Either is finished by Newton.
enum class SnapCrossing { MdRelaxation, EnergyMinimization };

// Where a path is, reported through PathSettings::on_progress (the library prints nothing).
struct PathProgress {
  std::size_t increment = 0;    // accepted increments so far
  double q_over_P = 0, eps_a = 0, eps_v = 0;
  int n_sliding = 0, n_open = 0;
  double seconds = 0;           // wall time since the path started
  double seconds_left = -1;     // stress control to q-max (no turning points), at the rate so far; -1: none
};

struct PathSettings {
  PathControl control = PathControl::Stress;
  double q_max = 1.0;            // q/P where the path ends (loading)
  double dq = 0.01;              // q/P per increment (stress control)
  double deps = 1e-5;            // axial strain per increment (strain control)
  std::vector<double> unload_at; // q/P turning points: unload to q = 0, then load again
  int max_increments = 100000;
  double tolerance = 1e-9;       // Newton: max scaled residual (force / a^2 P, torque / a^3 P, stress / P)
  // Accepted when Newton or the continuation stalls below it (linear convergence, the residual
  // falling by less than half per iteration, at a kink of the Coulomb projection: a contact at
  // |ft| = mu fn flipping between sticking and sliding): 10x below SPEC's 1e-4. Tighter values
  // cost iterations on such tails (1e-6: 3.3x the CPU of a prepared 4000-grain A path) and stop
  // weakly coordinated paths early (1e-7); docs/static-solver.md, "Stalls at a kink".
  double stall_tolerance = 1e-5;
  int max_iterations = 25;
  // Pseudo-transient continuation when Newton's line search stalls (incremental.cpp): initial
  // damping (relative to the tangent's diagonal) and iteration budget; 0 iterations: off.
  double continuation_damping = 1.0;
  int continuation_iterations = 200;
  // The continuation gives up (the increment is halved) when a rejected step would need more
  // damping than this: past ~1e2 the step's direction is that of the diagonally scaled residual
  // and only its length still shrinks, so a direction that did not lower the residual at 1/256 of
  // it does not at 1/10 000 either (docs/static-solver.md, "Soft modes and pseudo-transient
  // continuation").
  double continuation_max_damping = 300;
  int max_halvings = 8;
  // Halvings of a failing stress increment on loading before strain increments take over (below;
  // max_halvings where they do not), and before grains that carry nothing leave the network there.
  // Near a limit load stress increments succeed a few hundredths of the load step at a time, and
  // strain increments are cheaper there (docs/static-solver.md, "The continuation's merit").
  int takeover_after_halvings = 5;
  // Stress control: when an increment fails after takeover_after_halvings, continue with axial-strain
  // increments sized to the load step (strain control finds the equilibria near a peak that the
  // stress-controlled Newton misses) until q/P reaches the target or stops growing (LimitLoad).
  bool strain_takeover = true;
  // Local instabilities (axial-strain increments: strain control, or the takeover): where a
  // strain increment still fails after relax_after_halvings halvings, the fixed network has no
  // equilibrium near the last one (a grain or a cluster snaps through). The increment is then
  // crossed as MD NCC crosses it: the strain applied, the network's own contacts relaxed by MD at
  // fixed axial strain with the lateral stresses held (md::relax_at_fixed_axial_strain, viscous
  // normal damping relax_zeta, at most relax_steps steps), finished by Newton. 0 steps: off.
  long relax_steps = 400000;
  SnapCrossing crossing = SnapCrossing::MdRelaxation;
  int relax_after_halvings = 3;
  double relax_zeta = 0.5;
  // How the strain of a crossing is applied: through the strain rate at this inertia number (as
  // MD NCC applies it), then the relaxation; 0: the strain applied at once, affinely, every
  // contact loaded by the law over that motion. docs/static-solver.md, "Robustness".
  double relax_inertia = 1e-5;
  // With relaxations, q/P drops at each snap and rises again; the path ends as LimitLoad when q/P
  // has not risen by limit_q_tolerance over an axial strain of limit_strain_window x the strain
  // where it last did (or in two smooth increments in a row, as without relaxations).
  double limit_strain_window = 0.5;
  double limit_q_tolerance = 2e-4;  // q/P: a smaller rise along a plateau is not a new peak
  double regularization = 1e-10; // diagonal shift of the grain block, relative to its mean
  // GMRES's relative tolerance where the Newton residual is below 1e-3 is 1e-4; with
  // adaptive_forcing, loosened where less is enough to land below a tenth of `tolerance`
  // (incremental.cpp, tangent_step). Off by default: it saves GMRES iterations on A states but
  // changes the snap sequence and limit load of a C path (docs/static-solver.md, "Where the CPU goes").
  bool adaptive_forcing = false;
  // GMRES preconditioner (tangent.hpp, amg.hpp): the CHOLMOD factor of the tangent's symmetric
  // part, hypre BoomerAMG on it (needs a build with hypre), or Auto: the factor unless its
  // predicted size passes TangentSolverSettings::amg_above_factor_nonzeros (large networks).
  // Same results within the tolerances.
  Preconditioner preconditioner = Preconditioner::Auto;
  // The contact law over an increment in this many equal steps along the straight DOF path
  // (update_contact each; the Newton tangent is the sub-stepped law's own, by forward derivatives
  // through the sub-steps). 1: one step.
  int law_substeps = 1;
  double verify_tol = 1e-4;      // SPEC §3 equilibrium criteria, for the independent check
  // Stability of each accepted equilibrium as MD NCC loads it (axial strain fixed, lateral
  // stresses held), from the consistent tangent K Newton converged with (statuses frozen).
  // Newton accepts an equilibrium whether it is stable or not. Two measures per increment
  // (IncrementRecord): the sign of det K (sparse LU): negative means an odd number of negative
  // real eigenvalues of M^-1 K, a mode that grows in a dynamic test, so the equilibrium is
  // unstable (positive proves nothing: an even number, or complex pairs); and the number of
  // negative eigenvalues of (K + K^T) / 2 (LDL^T inertia), the directions of negative
  // second-order work, which every sliding contact's non-associated coupling (mu dFN along the
  // slip, no stiffness along it) brings. A diagnostic: one LU and one LDL^T per increment.
  bool stability = false;
  // And the same det K with the sticking contacts within this fraction of their Coulomb cone
  // (|FT| >= (1 - margin) mu FN) set sliding along FT: the softer tangent a finite perturbation
  // would meet (IncrementRecord::det_sign_near_cone).
  double stability_cone_margin = 0.01;
  bool certify_failure = true;   // Ipopt capacity at a failure (FailureCertificate)
  const std::atomic<bool>* stop_requested = nullptr;
  // Called after an accepted increment, at most every progress_seconds of wall time (<= 0 or
  // no callback: no report). The command-line tool prints it on stderr.
  std::function<void(const PathProgress&)> on_progress;
  double progress_seconds = 5.0;
};

struct IncrementRecord {
  double eps_a = 0, eps_v = 0, q_over_P = 0;
  double sigma[3] = {0, 0, 0};
  int n_sliding = 0, n_open = 0, iterations = 0, halvings = 0;
  int gmres_iterations = 0, factorizations = 0;  // linear algebra of this increment (halved tries included)
  double residual = 0;           // independent check: max of the scaled force, torque, stress errors
  double max_force = 0, max_torque = 0, stress_error = 0;
  double coulomb_excess = 0;     // max (|FT| - mu FN) / (mu <FN>), <= 1e-9 when satisfied
  double min_slip_work = 0;      // min over sliding contacts of -FT.d(u_t) / (<FN> a), >= 0 ok
  // Pairs outside the fixed network that overlap (h > 0): contacts the network ignores, as MD
  // NCC does. Where they appear the fixed-network response stops describing the packing (new
  // contacts would form: regime II). Deepest of them as h / min(Ri, Rj).
  int n_new_contacts = 0;
  double max_new_overlap = 0;
  long relax_md_steps = 0;       // MD steps of the relaxation this increment needed (0: none)
  // PathSettings::stability: the sign of the tangent's determinant at this equilibrium (-1:
  // unstable, 1: no real negative mode of odd count; 0: not checked, or the LU failed), and
  // the negative eigenvalues of its symmetric part (-1: not checked, or the LDL^T broke down).
  int det_sign = 0;
  int negative_modes = -1;
  // PathSettings::stability_cone_margin: how many sticking contacts were that close to their
  // cone, and the sign of det K with them sliding (0: not checked, or the LU failed).
  int near_cone = 0, det_sign_near_cone = 0;
};

// LimitLoad: under stress control, q/P stopped growing (a peak or a plateau, found by the
// strain-controlled increments that take over when a stress increment fails: StaticPath::run).
// The path's physical end; PathResult::info.status is its Status (to_status):
//   ReachedQmax, LimitLoad -> Success (the path found what the network does);
//   NoEquilibrium -> NotConverged; Singular -> NumericalIssue; VerificationFailed -> Rejected;
//   MaxIncrements -> BudgetExhausted; Stopped -> Stopped.
// NetworkLost: past the peak (q_peak, the limit load), a snap's relaxation found the network come
// apart (lateral stresses lost, as MD NCC loses the sample: md triax's sample_lost).
enum class PathEnd { ReachedQmax, LimitLoad, NetworkLost, NoEquilibrium, Singular, VerificationFailed, MaxIncrements,
                     Stopped };
const char* to_string(PathEnd e);
// The path ended at the network's own limit (LimitLoad, NetworkLost): q_peak is its limit load.
inline bool limit_end(PathEnd e) { return e == PathEnd::LimitLoad || e == PathEnd::NetworkLost; }
Status to_status(PathEnd e);
// The end of a path whose snap crossing ran out of MD steps before the network came to rest,
// the peak so far q_peak (0: none yet), MD having left max force `force` (a^2 P), torque
// (a^3 P) and lateral stress error `stress` (P): NetworkLost when the lateral stresses are lost
// once a load was carried, from the peak itself or past it (stress >=
// md::TriaxialSettings::lost_stress_error, md triax's sample_lost); LimitLoad when all three are
// inside the SPEC tolerance verify_tol after a peak (the network creeps at fixed strain: no static
// equilibrium near, MD NCC flows there); else NoEquilibrium.
PathEnd failed_crossing_end(double force, double torque, double stress, double q_peak, double verify_tol);

// An increment's residual R = G^T f - f_ext in the solver's units: forces / a^2 P, torques /
// a^3 P, stresses / P (the stress rows are V sigma, divided by V). `max` is the largest per grain
// or axis (Newton's convergence test); `merit` the RMS over the grain unknowns, each stress row
// added as if its error were spread over every active grain (the pseudo-transient
// continuation's descent test). Unweighted, three stress rows among ~6N grain
// rows hardly count: a stress increment's load, all in the axial row, was invisible to the
// continuation, which then refused the steps that carry it into the grains, and the measure
// depended on N (a packing and its periodic replicas differ; weighted, they do not).
struct ScaledResidual {
  double max = 0;
  double merit = 0;
};
ScaledResidual scaled_residual(const Eigen::VectorXd& R, const DofLayout& d, double a, double P, double volume);

// Where a path fails (no equilibrium, singular tangent): Ipopt's rigid-grain capacity of the
// network at the last accepted state (capacity.hpp), which tells the network's failure from the
// solver's up to O(1/kappa) where its bounds are tight: no admissible force state exists above
// its dual bound.
struct FailureCertificate {
  bool checked = false;
  std::string status;            // the capacity solver's status
  double q_over_P = 0;           // verified capacity (primal lower bound)
  double upper_bound = 0;        // dual bound (inf when none)
  bool at_capacity = false;      // the path failed within 1e-3 of the bound
  // "capacity not certified: ...", or judge_failure's: "at the rigid capacity ...", "below the
  // rigid capacity: ..." (two forms: a limit load, or a solver failure), "within the certified
  // bounds ... not decided".
  std::string verdict;
};
// Sets f.at_capacity and f.verdict for a path that failed at q_failed (its peak where limit_load),
// from f's certified bounds: at the capacity (q_failed within 1e-3 of the upper bound), below it
// (more than 1e-3 under the lower bound), or, between the two, not decided.
void judge_failure(FailureCertificate& f, double q_failed, bool limit_load);

// A load reversal (--unload-at) and the Young modulus E_m of the network there (ModuliSolver,
// normal strains, contacts touching at the turn): the slope the unloading should start with
// (SPEC §7 check 4), without writing the state out and reading it back (a state that carries
// overlaps the fixed network ignores may be refused as input: IncrementRecord::n_new_contacts).
struct TurningPoint {
  std::size_t record = 0;  // index into PathResult::records
  double q_over_P = 0, eps_a = 0;
  double E_m = 0;          // NaN when the moduli solver failed
};

struct PathResult {
  std::vector<IncrementRecord> records;  // records[0]: the initial state
  std::vector<TurningPoint> turns;
  PathEnd end = PathEnd::MaxIncrements;
  // status = to_status(end), message = why the path ended (the CLI's and JSON's `reason`),
  // iterations = accepted increments, seconds = wall time.
  SolverInfo info;
  double q_end = 0;                      // q/P of the last accepted increment
  double q_peak = 0;                     // largest q/P along the path
  double takeover_q = -1;                // q/P where strain increments took over (-1: never)
  double new_contacts_q = -1;            // q/P of the first increment with a new contact (-1: none)
  double unstable_q = -1;                // PathSettings::stability: q/P of the first accepted
                                         // increment with det K < 0 (-1: none)
  double pressure = 0;                   // P: the lateral stresses held
  double seconds = 0;             // wall time
  double cpu_seconds = 0;         // process CPU time over the run (all threads)
  int factorizations = 0, gmres_iterations = 0, lu_solves = 0;
  int continuation_iterations = 0;        // pseudo-transient continuation iterations (incremental.cpp)
  int renetworks = 0;                     // restarts on a smaller network: grains that carry nothing left it
  int removed_grains = 0;                 // grains removed that way
  int relaxations = 0;                    // increments crossed by MD relaxation (PathSettings::relax_steps)
  // Relaxed increments Newton could not finish to `tolerance` but that meet half the SPEC's
  // equilibrium tolerance (verify_tol / 2), accepted there and verified like any other.
  int accepted_at_spec_tolerance = 0;
  long relax_md_steps = 0;
  double relax_seconds = 0;
  // SnapCrossing::EnergyMinimization: crossings the minimizer made, those it failed (then
  // crossed by MD relaxation), its Ipopt iterations and wall time.
  int energy_crossings = 0, energy_failures = 0;
  long energy_iterations = 0;
  double energy_seconds = 0;
  double factor_seconds = 0, gmres_seconds = 0, assembly_seconds = 0;  // wall time of each part
  double setup_seconds = 0;      // pattern, slots and symbolic analysis (once per path)
  // Finer profile (wall time): the preconditioner's solves inside gmres_seconds, the residual
  // evaluations (the contact law over the increment: start points, line searches, continuation),
  // the independent verification of accepted increments; Newton and continuation iterations.
  double precondition_seconds = 0, evaluate_seconds = 0, verify_seconds = 0;
  int evaluations = 0, newton_iterations = 0;
  int active_grains = 0, contacts = 0;
  // The preconditioner the (last) network's solver used, Auto resolved, and CHOLMOD's predicted
  // nnz(L) for that network (the analysis behind Auto; 0 with Amg asked for).
  Preconditioner preconditioner = Preconditioner::Cholmod;
  double factor_nonzeros = 0;
  State final_state;
  FailureCertificate capacity;    // filled when the path failed and settings.certify_failure
};

// The state with the contacts that touch (h > 0) only: a path's final state keeps the network's
// opened contacts, which a State file does not hold.
State with_touching_contacts(State s);

class StaticPath {
 public:
  explicit StaticPath(PathSettings settings = {}) : settings_(std::move(settings)) {}
  // Runs the path from an equilibrium state (refused with qg::Error otherwise).
  PathResult run(const State& initial) const;

 private:
  PathSettings settings_;
};

// The Newton tangent of one increment against central differences of its residual: a check of
// the closed form (one law step) and of the forward derivatives through the law's sub-steps.
// From the equilibrium state s, the increment is `strain` on the axial strain plus random grain
// motions of `noise` a, rotations of `noise` rad and strains of `noise` (seeded); along three
// random directions of that size v, the error |J v + (R(dq + h v) - R(dq - h v)) / 2h| / |J v|
// (h = 1e-4, scaled rows) of J = -dR/dq. closed_form: the one-step closed form whatever the
// sub-steps (the sub-stepped law's tangent until 2026-12-25), for comparison.
struct TangentCheck {
  double max_relative_error = 0;
  int contacts = 0, sliding = 0;  // network contacts, and those sliding over the increment
};
TangentCheck check_increment_tangent(const State& s, int law_substeps, double strain, double noise, unsigned seed,
                                     bool closed_form = false);

// The path's CSV and JSON summary: quasigran/io/path_output.hpp.

}  // namespace qg::statics
