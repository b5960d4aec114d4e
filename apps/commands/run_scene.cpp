// run SCENE: a study described by a scene file (data/scenes/*.scene), run end to end.
#include "commands/command.hpp"
#include "quasigran/io/scene.hpp"
#include "quasigran/io/state_io.hpp"
#include "quasigran/md/gas.hpp"

#include <filesystem>
#include <memory>

namespace qg::cli {

namespace fs = std::filesystem;

namespace {
int run_scene(const std::string& path) {
  const Scene scene = Scene::read(path);
  scene.require_known({"job", "grains", "seed", "solid_fraction", "diameter", "pressure", "mu",
                       "zeta", "max_steps", "control_inertia", "out"});
  const std::string job = scene.text("job", "compress");
  if (job != "compress") throw Error(path + ": unknown job '" + job + "' (known: compress)");
  const long n = scene.integer("grains", 500);
  if (n < 2) throw Error(path + ": 'grains' must be at least 2");
  const fs::path out = fs::path(scene.text("out", "results/default"));
  fs::create_directories(out);
  State state = md::random_gas(static_cast<std::size_t>(n), scene.number("solid_fraction", 0.3),
                                       static_cast<std::uint64_t>(scene.integer("seed", 1)),
                                       scene.number("diameter", 1e-3));
  CompressArgs a;
  a.pressure = scene.number("pressure", 100e3);
  a.mu = scene.number("mu", 0.0);
  a.zeta = scene.number("zeta", 0.7);
  a.max_steps = scene.integer("max_steps", 2'000'000);
  a.control_inertia = scene.number("control_inertia", 1e-3);
  const int rc = compress_and_save(state, a, (out / "state.state").string());
  write_state(state, (out / "state.vtk").string());
  print_info(state, false);
  return rc;
}

}  // namespace

Command add_run_command(CLI::App& app) {
  auto input = std::make_shared<std::string>();
  auto* cmd = app.add_subcommand("run", "run a scene file end to end");
  cmd->add_option("SCENE", *input, "scene file (data/scenes/*.scene)")->required();
  return {cmd, [input] { return run_scene(*input); }};
}

}  // namespace qg::cli
