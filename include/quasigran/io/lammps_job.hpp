#pragma once
// A Quasigran job (isotropic compression or triaxial test) written out for LAMMPS: the data file
// and an input script that runs the same physics (SPEC §2-3) with pair granular, so that
// `mpirun -np K lmp -in DIR/in.<job>` reproduces `quasigran compress|triax` on many ranks.
// docs/lammps.md lists what maps exactly and what differs.
#include "quasigran/core/state.hpp"
#include "quasigran/md/compress.hpp"
#include "quasigran/md/triaxial.hpp"

#include <string>
#include <vector>

namespace qg {

enum class LammpsJobKind { Compress, Triax };

// The options of `quasigran compress` and `quasigran triax` that the script reproduces, with the
// same defaults (read from md::Settings, md::CompressSettings, md::TriaxialSettings and
// md::RunSettings) and meanings (apps/commands/md_commands.cpp, apps/commands/triax.cpp).
struct LammpsJobSettings {
  LammpsJobKind kind = LammpsJobKind::Triax;
  double pressure = 0;           // compress: target (> 0); triax: lateral stress, 0 = the state's
  double mu = -1, zeta = -1;     // < 0: the state's material
  // 0: the command's default (compress md::CompressSettings::max_steps, triax unbounded)
  long max_steps = 0;
  double dt_safety = md::Settings{}.dt_safety;  // time step rule of md::Settings
  double skin = md::Settings{}.skin;            // Verlet skin in mean diameters
  // compress: the engine's stress control (md::Settings)
  double control_inertia = md::Settings{}.control_inertia, control_gain = md::Settings{}.control_gain,
         control_deadband = md::Settings{}.control_deadband;
  // triax (md::TriaxialSettings)
  double inertia = md::TriaxialSettings{}.inertia, strain_max = md::TriaxialSettings{}.strain_max,
         record_strain = md::TriaxialSettings{}.record_strain,
         control_bandwidth = md::TriaxialSettings{}.control_bandwidth;
  // Before a triaxial test: at most this many steps with every axis held at P by the compress
  // control, stopped at SPEC §3 equilibrium, to rebuild the tangential forces a data file cannot
  // carry. 0: none.
  long settle_steps = 0;
  long dump_every = 0;           // steps between atom + contact dumps; 0: only the final ones
  long check_interval = md::RunSettings{}.check_interval;  // steps between equilibrium checks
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
