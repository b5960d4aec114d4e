// The scene job `compress` (study/scene_compress.hpp), on md::compress_isotropic directly.
#include "quasigran/study/scene_compress.hpp"

#include "quasigran/analysis/packing.hpp"
#include "quasigran/core/types.hpp"
#include "quasigran/io/state_io.hpp"
#include "quasigran/md/compress.hpp"
#include "quasigran/md/gas.hpp"
#include "quasigran/study/scene_events.hpp"

#include <filesystem>

namespace qg::study {

namespace fs = std::filesystem;
using nlohmann::json;

json compress_summary(const State& state, const md::RunResult& run, long steps, double wall_seconds,
                      const std::string& state_file) {
  json summary = describe(state);
  summary["equilibrium"] = run.equilibrium;
  summary["stopped_by_signal"] = run.stopped;
  summary["steps"] = steps;
  summary["wall_seconds"] = wall_seconds;
  summary["state_file"] = state_file;
  const auto& e = run.last.equilibrium;
  summary["equilibrium_criteria"] = {{"force", e.force},         {"torque", e.torque},
                                     {"kinetic", e.kinetic},     {"stress", e.stress},
                                     {"force_tol", e.force_tol}, {"kinetic_tol", e.kinetic_tol}};
  return summary;
}

SceneCompressResult run_scene_compress(const SceneCompressSettings& s, const Hooks& hooks) {
  if (s.grains < 2) throw Error("compress: 'grains' must be at least 2");
  const fs::path out(s.out);
  std::error_code ec;
  fs::create_directories(out, ec);
  if (ec || !fs::is_directory(out)) throw Error("compress: cannot create directory '" + s.out + "'");
  SceneCompressResult r;
  r.state = md::random_gas(s.grains, s.solid_fraction, s.seed, s.sizes);
  if (s.mu >= 0) r.state.material.mu = s.mu;
  if (s.zeta >= 0) r.state.material.zeta = s.zeta;
  md::Settings settings;
  settings.control_inertia = s.control_inertia;
  md::RunOptions run;
  run.max_steps = s.max_steps;
  run.stop_requested = hooks.stop;
  if (hooks.on_progress)
    run.on_progress = [&](const md::Progress& p) { hooks.on_progress(scene_events::md_progress("compress", p)); };
  const auto result = md::compress_isotropic(r.state, s.pressure, settings, run);
  r.equilibrium = result.run.equilibrium;
  r.stopped = result.run.stopped;
  r.steps = result.steps;
  r.wall_seconds = result.wall_seconds;
  // The `compress` command's files: the state (.unfinished short of equilibrium), its history
  // and summary beside it.
  r.state_file = (out / (r.equilibrium ? "state.state" : "state.unfinished.state")).string();
  write_state(r.state, r.state_file);
  md::write_history_csv(result.history, (out / "state.history.csv").string());
  r.summary = compress_summary(r.state, result.run, r.steps, r.wall_seconds, r.state_file);
  write_file_atomic((out / "state.summary.json").string(), [&](std::ostream& o) { o << r.summary.dump(2) << '\n'; });
  write_state(r.state, (out / "state.vtk").string());
  return r;
}

}  // namespace qg::study
