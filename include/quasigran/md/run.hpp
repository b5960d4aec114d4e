#pragma once
// Driving an engine: run until SPEC §3 equilibrium or a step budget, with progress reports.
#include "quasigran/core/solver_info.hpp"
#include "quasigran/md/engine.hpp"

#include <atomic>
#include <functional>
#include <string>

namespace qg::md {

struct Progress {
  long steps = 0;
  double time = 0, wall_seconds = 0, steps_per_second = 0;
  EquilibriumReport equilibrium;
  double pressure = 0, solid_fraction = 0;
  std::size_t contacts = 0;
};

struct RunSettings {
  long max_steps = 1'000'000;
  long check_interval = 200;          // steps between equilibrium checks
  double progress_seconds = 5.0;      // wall seconds between progress reports (<= 0: none)
  // Called every progress_seconds; unset: no report (the library prints nothing). The CLI prints
  // format_progress(p) on stderr.
  std::function<void(const Progress&)> on_progress;
  std::function<void(const Progress&)> on_check;     // at every equilibrium check (history)
  const std::atomic<bool>* stop_requested = nullptr;               // polled between checks (signal handler)
};

struct RunResult {
  // Success: SPEC §3 equilibrium reached; Stopped: stop_requested was raised; BudgetExhausted:
  // max_steps run first. iterations: MD steps of this call; seconds: its wall time.
  SolverInfo info;
  Progress last;                      // at the last equilibrium check
};

RunResult run_to_equilibrium(Engine& engine, const RunSettings& options);

// One line: "steps 12000  t 1.2e-3 s  P 1.0e5 Pa  phi 0.6371  ... 8.1e5 steps/s".
std::string format_progress(const Progress& p);

}  // namespace qg::md
