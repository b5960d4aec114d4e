#include "quasigran/md/run.hpp"

#include "quasigran/analysis/packing.hpp"

#include <chrono>
#include <cstdio>

namespace qg::md {

std::string format_progress(const Progress& p) {
  char buf[256];
  std::snprintf(buf, sizeof buf,
                "steps %ld  t %.3e s  P %.4g Pa  phi %.4f  contacts %zu  |F|/a2P %.2e  Ek %.2e  "
                "stress err %.2e  %.3g steps/s",
                p.steps, p.time, p.pressure, p.solid_fraction, p.contacts, p.equilibrium.force,
                p.equilibrium.kinetic, p.equilibrium.stress, p.steps_per_second);
  return buf;
}

RunResult run_to_equilibrium(Engine& engine, const RunSettings& options) {
  using clock = std::chrono::steady_clock;
  const auto start = clock::now();
  auto last_report = start;
  const State& state = engine.state();
  const long first_step = engine.steps();
  RunResult result;
  const auto snapshot = [&] {
    Progress p;
    p.steps = engine.steps();
    p.time = state.time;
    p.wall_seconds = std::chrono::duration<double>(clock::now() - start).count();
    p.steps_per_second = p.wall_seconds > 0 ? static_cast<double>(p.steps - first_step) / p.wall_seconds : 0;
    p.equilibrium = engine.equilibrium();
    p.pressure = engine.stress().trace() / 3;
    p.solid_fraction = solid_fraction(state);
    p.contacts = engine.contact_count();
    return p;
  };
  while (true) {
    result.last = snapshot();
    if (options.on_check) options.on_check(result.last);
    if (result.last.equilibrium.ok()) {
      result.info = {Status::Success, "equilibrium"};
      break;
    }
    if (engine.steps() - first_step >= options.max_steps) {
      result.info = {Status::BudgetExhausted, "step budget exhausted (" + std::to_string(options.max_steps) +
                                                  " steps), NOT in equilibrium"};
      break;
    }
    if (options.stop_requested && *options.stop_requested) {
      result.info = {Status::Stopped, "stopped"};
      break;
    }
    const auto now = clock::now();
    if (options.progress_seconds > 0 &&
        std::chrono::duration<double>(now - last_report).count() >= options.progress_seconds) {
      last_report = now;
      if (options.on_progress) options.on_progress(result.last);
    }
    engine.run(std::min(options.check_interval, options.max_steps - (engine.steps() - first_step)));
  }
  result.info.iterations = result.last.steps - first_step;
  result.info.seconds = result.last.wall_seconds;
  return result;
}

}  // namespace qg::md
