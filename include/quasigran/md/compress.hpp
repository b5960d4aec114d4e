#pragma once
// Isotropic compression (or decompression) under stress control until SPEC §3 equilibrium.
#include "quasigran/md/run.hpp"

#include <string>
#include <vector>

namespace qg::md {

struct HistoryRow {
  double time, solid_fraction, pressure, z, kinetic_energy;
};

// The defaults of an isotropic compression job, the one place they live: study::CompressOptions
// (`quasigran compress`, Python's compress), the compress scene (study::SceneCompressSettings)
// and `export-lammps --job compress` read them. The engine's own (control_inertia, control_gain,
// dt_safety, ncc) are md::Settings'; md::prepare's stages have their own budget
// (PrepareSettings::max_steps).
struct CompressSettings {
  double pressure = 100e3;     // target isotropic pressure [Pa]
  long max_steps = 2'000'000;  // step budget (RunSettings::max_steps of the compression)
};

struct CompressResult {
  // As RunResult::info (Success: equilibrium), iterations: MD steps, seconds: the whole call.
  SolverInfo info;
  Progress last;                    // at the last equilibrium check
  std::vector<HistoryRow> history;  // one row per equilibrium check
};

// Drives every axis to `pressure` with the state's material (friction, damping) until
// equilibrium or options.max_steps. state.contacts holds the final contacts on return.
// The rate cap settings.control_inertia applies while the pressure is more than 1% off its
// target; from then on the cap is at most kSettleInertia, so that the cell stops shearing the
// packing faster than it can settle (a near-jammed frictionless packing under the faster cap
// keeps rearranging: docs/md-engine.md, "Integration and cell").
constexpr double kSettleInertia = 1e-3;
CompressResult compress_isotropic(State& state, double pressure, const Settings& settings,
                                  const RunSettings& options);

// CSV with a header line: time,solid_fraction,pressure,z,kinetic_energy. With `append`, the rows
// of an existing history at `path` are kept and only the later rows (time past its last) added:
// a resumed compression's file holds the whole history.
inline constexpr const char* kHistoryHeader = "time,solid_fraction,pressure,z,kinetic_energy";
void write_history_csv(const std::vector<HistoryRow>& rows, const std::string& path, bool append = false);

}  // namespace qg::md
