#pragma once
// The triaxial test in MD (SPEC §3): axis 1 shortened at a constant strain rate set by an
// inertia number, axes 2 and 3 held at the lateral stress P, optional load reversals.
//
// Lateral control. The engine's own stress control is first order (strain rate proportional to
// the stress error), which lags behind by an error proportional to the lateral strain rate the
// test demands: at I = 1e-3 that is several percent of P. The test therefore drives the lateral
// axes itself with a PI controller, d eps_lat/dt = u + w (P - sigma)/M, du/dt = (w^2/4)(P - sigma)/M,
// critically damped for a sample of lateral modulus M, which follows a constant demanded rate with
// no steady error. M is the packing's Voigt (affine, normal-contact) modulus, an upper bound of the
// true one, so the loop is never faster than designed; w = bandwidth / tau, tau the time a
// compression wave of that modulus takes to cross the cell. The bandwidth is a numerical parameter:
// quasistatic results must not depend on it (docs/triaxial.md shows it).
#include "quasigran/core/solver_info.hpp"
#include "quasigran/md/engine.hpp"

#include <atomic>
#include <nlohmann/json.hpp>
#include <functional>
#include <string>
#include <vector>

namespace qg::md {

struct TriaxialRow;

// A snapshot of the running test: the State exactly as the MD has it at the end of one step
// (contacts with their history and sliding flags written back, velocities, cell, control, time),
// handed to TriaxialSettings::on_snapshot. The run goes on unperturbed.
struct TriaxialSnapshot {
  bool reversal = false;    // taken at a load reversal (else a point along the path)
  int index = 0;            // 1, 2, ...: the reversal number, or the path snapshot number
  long step = 0;            // MD steps since the start of the test
  std::size_t row = 0;      // the CSV row taken at the same instant (same strains, time)
  // The row's stress is the MD one, from the total pair forces; a State holds the elastic forces
  // only: contact_stress + kinetic_stress of the snapshot + viscous_stress = the row's stress.
  // viscous_stress is the viscous normal forces' part (zeta > 0; it grows with the strain rate).
  Mat3 viscous_stress = Mat3::Zero();
};

// The test's start (TriaxialSettings::on_start): lateral stress P, inertial time T, axial strain
// rate, lateral Voigt modulus M and wave crossing time tau (see the header's lateral control).
struct TriaxialStart {
  double pressure = 0, inertial_time = 0, rate = 0, lateral_modulus = 0, wave_crossing = 0;
};

// Where the running test is (TriaxialSettings::on_progress, every progress_seconds).
struct TriaxialProgress {
  double eps_a = 0, q_over_p = 0, eps_v = 0;
  double steps_per_second = 0;
  double seconds_left = 0;  // if the remaining strain is covered at the current rate (reversals ignored)
};

// The lines the CLI prints on stderr (no newline): "triax: P ... wave crossing ... s" and
// "triax: eps_a ...  q/P ...  eps_v ...  ... steps/s  ~... s left".
std::string format_triaxial_start(const TriaxialStart& s);
std::string format_triaxial_progress(const TriaxialProgress& p);

struct TriaxialSettings {
  double inertia = 1e-3;            // I = eps_dot_1 sqrt(m / (a P))
  double strain_max = 0.05;         // axial strain where the test ends
  std::vector<double> reverse_at;   // axial strains where the loading direction flips
  double pressure = 0;              // lateral stress P; 0: the state's mean stress
  double record_strain = 0;         // axial strain between CSV rows; 0: min(1e-5, strain_max / 1000)
  double control_bandwidth = 5;     // lateral PI bandwidth, in units of 1/tau (stable to 10 and beyond)
  long max_steps = 2'000'000'000;
  // Snapshots (see TriaxialSnapshot): at every reversal point (the step where eps_a passes it,
  // before the rate flips); every `snapshot_every` of axial strain travelled (sum of |d eps_a|,
  // so reversals included); and where eps_a first passes each of `snapshot_at` (first loading
  // branch, increasing values in (0, strain_max)). Each adds a CSV row at that step if there
  // was none.
  bool snapshot_at_reversals = false;
  double snapshot_every = 0;        // 0: none
  std::vector<double> snapshot_at;
  std::function<void(const State&, const TriaxialSnapshot&, const TriaxialRow&)> on_snapshot;
  // The test stops ("sample_lost") when the sample can no longer be held: a lateral stress off
  // its target by more than lost_stress_error * P (the PI control keeps it within ~1e-3 P in a
  // quasistatic test), or the force-carrying coordination z below min_coordination (no network
  // left: in NCC, once the initial contacts have come apart). Checked at every CSV row; the
  // summary's peak is taken over the rows where the sample was still held.
  double lost_stress_error = 0.5;
  double min_coordination = 1.0;
  // Reports (unset: none; the library prints nothing). With progress_seconds <= 0, neither is
  // called; else on_start once, and on_progress every progress_seconds of wall time.
  double progress_seconds = 5;
  std::function<void(const TriaxialStart&)> on_start;
  std::function<void(const TriaxialProgress&)> on_progress;
  const std::atomic<bool>* stop_requested = nullptr;
};

struct TriaxialRow {
  double time, eps_a, eps_v, sigma1, sigma2, sigma3, q_over_p, z, z_star, sliding_fraction,
      kinetic_energy, inertia;
  int branch;                       // 0 = first loading, 1 = first reversal, ...
};

// Where the test ended (TriaxialResult::end), and its Status (TriaxialResult::info.status):
//   StrainMax ("strain_max": eps_a reached strain_max while loading) -> Success;
//   QBackToZero ("q_back_to_zero": unloading brought q back to 0) -> Success;
//   MaxSteps ("max_steps") -> BudgetExhausted; Stopped ("stopped": the stop flag) -> Stopped;
//   SampleLost ("sample_lost": the sample could no longer be held, lost_reason) -> Rejected.
enum class TriaxialEnd { StrainMax, QBackToZero, MaxSteps, Stopped, SampleLost };
const char* to_string(TriaxialEnd e);  // the strings above (the summary's "end_reason")
Status to_status(TriaxialEnd e);

struct TriaxialResult {
  std::vector<TriaxialRow> rows;
  TriaxialEnd end = TriaxialEnd::MaxSteps;
  // status = to_status(end); message: to_string(end), or lost_reason when the sample was lost;
  // iterations: the MD steps of the test; seconds: its wall time.
  SolverInfo info;
  std::string lost_reason;          // why the sample was lost (end SampleLost)
  std::size_t held_rows = 0;        // rows before the sample was lost (all of them otherwise)
  double pressure = 0, dt = 0;
  // Pairs going from apart to touching since the start. In NCC these are initial contacts that
  // opened and closed again: the list itself never grows.
  std::size_t contacts_created = 0;
  nlohmann::json summary() const;   // peak, dilatancy onset, tangent moduli; see triaxial.cpp
};

// Affine (Voigt) modulus d sigma_aa / d eps_aa from the normal contact stiffnesses:
// (1/V) sum_c KN (n_a r_a)^2. An upper bound of the packing's lateral stiffness: the modulus M
// of the lateral PI controller (here and in the LAMMPS export).
double voigt_axis_modulus(const State& s, int a);

// Runs the test on `state` in place (state.contacts holds the final contacts on return).
TriaxialResult run_triaxial(State& state, const TriaxialSettings& options, Settings settings = {});

// A snapshot brought to rest for the static solver (moduli, static paths), which needs grains in
// equilibrium: a copy of `snapshot` run with axis 1 frozen (zero strain rate) and axes 2 and 3
// held at `pressure` by the engine's stress control, until every grain's net force and torque
// are below `force_tol` (in a^2 P, a^3 P) and the lateral stresses within 1e-4 P of `pressure`
// (the SPEC §3 criteria without the kinetic one), or `max_steps`. The snapshot is not touched.
// info: Success (at rest by those criteria) or BudgetExhausted (max_steps run), its message,
// iterations = MD steps run, seconds = wall time; Stopped when `stop` was raised (polled every
// 50 steps: the state is where MD was then).
struct RelaxResult {
  State state;
  SolverInfo info;
  EquilibriumReport report;     // at the end
};
// With `strain` != 0, the axial strain `strain` (compressive positive) is first applied through
// the strain rate, at the inertia number `inertia` (as a triaxial test applies it), the lateral
// stresses held; the relaxation at fixed axial strain follows. Its steps count in max_steps.
RelaxResult relax_at_fixed_axial_strain(const State& snapshot, double pressure, long max_steps,
                                        Settings settings = {}, double force_tol = 0.5e-4,
                                        double strain = 0.0, double inertia = 1e-5,
                                        const std::atomic<bool>* stop = nullptr);

// Least-squares slope of q against eps_a from the start of `branch` over |q - q_0| <= window * P:
// the tangent modulus at the start of a branch (the initial Young modulus for branch 0).
double branch_tangent_modulus(const std::vector<TriaxialRow>& rows, int branch, double pressure,
                              double window);

// CSV: time,eps_a,eps_v,sigma_1,sigma_2,sigma_3,q_over_P,z,z_star,sliding_fraction,
// kinetic_energy,inertia_number,branch.
void write_triaxial_csv(const std::vector<TriaxialRow>& rows, const std::string& path);

}  // namespace qg::md
