#pragma once
// A Quasigran job (isotropic compression or triaxial test) written out for LAMMPS: the data file
// and an input script that runs the same physics (SPEC §2-3) with pair granular, so that
// `mpirun -np K lmp -in DIR/in.<job>` reproduces `quasigran compress|triax` on many ranks.
// docs/lammps.md lists what maps exactly and what differs.
#include "quasigran/core/state.hpp"

#include <string>
#include <vector>

namespace qg {

enum class LammpsJobKind { Compress, Triax };

// The options of `quasigran compress` and `quasigran triax` that the script reproduces, with the
// same defaults and meanings (apps/commands/md_commands.cpp, apps/commands/triax.cpp).
struct LammpsJobSettings {
  LammpsJobKind kind = LammpsJobKind::Triax;
  double pressure = 0;           // compress: target (> 0); triax: lateral stress, 0 = the state's
  double mu = -1, zeta = -1;     // < 0: the state's material
  long max_steps = 0;            // 0: the command's default (compress 2e6, triax unbounded)
  double dt_safety = 0.1;        // time step rule of md::Settings
  double skin = 0.1;             // Verlet skin in mean diameters (md::Settings::skin)
  // compress: the engine's stress control (md::Settings)
  double control_inertia = 1e-3, control_gain = 0.5, control_deadband = 0.5e-4;
  // triax (md::TriaxialSettings)
  double inertia = 1e-3, strain_max = 0.05, record_strain = 0, control_bandwidth = 5;
  // Before a triaxial test: at most this many steps with every axis held at P by the compress
  // control, stopped at SPEC §3 equilibrium, to rebuild the tangential forces a data file cannot
  // carry. 0: none.
  long settle_steps = 0;
  long dump_every = 0;           // steps between atom + contact dumps; 0: only the final ones
  long check_interval = 200;     // steps between equilibrium checks (md::RunSettings)
};

// What was written and the numbers the script uses.
struct LammpsJob {
  std::string data_file, script_file, dir;
  double dt = 0, pressure = 0, inertial_time = 0, rate = 0;   // rate: triax axial strain rate
  long steps = 0;                 // length of the main run (compress: the budget)
  double tsuji_restitution = 0;   // the pair granular damping coefficient (tsuji model)
  double lateral_modulus = 0, control_omega = 0;              // triax lateral PI controller
  double max_tangential_ratio = 0;  // max |ft|/(mu fn) over the state's contacts: lost in LAMMPS
  std::vector<std::string> notes;   // differences the user should know about (for stderr)
};

// Checks the options (Error naming the option), writes DIR/packing.data, DIR/in.compress or
// DIR/in.triax and DIR/export.json atomically (DIR is created). The script's outputs go to DIR:
// <job>.csv, <job>.end, final.atoms.dump, final.contacts.dump and dump/ (dump_every > 0).
LammpsJob write_lammps_job(const State& state, const LammpsJobSettings& options, const std::string& dir);

// LAMMPS's "tsuji" damping polynomial alpha(e) and its inverse on [-1, 1]: pair granular's
// damping is alpha(e) sqrt(m* FN/h), SPEC §2's is 2 zeta sqrt(m* KN) = 2 zeta sqrt(3/2) sqrt(m* FN/h).
double tsuji_alpha(double e);
double tsuji_restitution_for_zeta(double zeta);

}  // namespace qg
