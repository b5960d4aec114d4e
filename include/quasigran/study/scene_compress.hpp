#pragma once
// The scene job `compress` (data/scenes/compress.toml): a random gas compressed to an isotropic
// equilibrium state by MD, written with its history and summary (as the `compress` command
// writes them) and a VTK view.
#include "quasigran/core/size_distribution.hpp"
#include "quasigran/core/state.hpp"
#include "quasigran/md/engine.hpp"
#include "quasigran/md/run.hpp"
#include "quasigran/study/hooks.hpp"

#include <cstdint>
#include <nlohmann/json.hpp>
#include <string>

namespace qg::study {

// The job's parameters and their defaults (the scene's keys, docs/reference/scenes.md).
struct SceneCompressSettings {
  std::size_t grains = 500;
  std::uint64_t seed = 1;
  double solid_fraction = 0.3;  // of the gas
  SizeDistribution sizes = SizeDistribution::monodisperse(1e-3);
  double pressure = 100e3;      // Pa
  double mu = 0;                // friction during the compression (< 0: the gas's own)
  double zeta = 0.7;            // normal damping, fraction of critical (< 0: the gas's own)
  long max_steps = 2'000'000;
  double control_inertia = md::Settings{}.control_inertia;  // cap on the compression rate
  std::string out = "results/default";                        // output directory
};

struct SceneCompressResult {
  bool equilibrium = false;
  bool stopped = false;      // Hooks::stop was raised
  long steps = 0;
  double wall_seconds = 0;
  std::string state_file;    // OUT/state.state, or OUT/state.unfinished.state
  nlohmann::json summary;    // OUT/state.summary.json
  State state;               // the compressed state
};

// Writes OUT/state.state (state.unfinished.state when the step budget ran out or the job was
// stopped), OUT/state.history.csv, OUT/state.summary.json and OUT/state.vtk. Progress events:
// stage "compress" (events.hpp).
SceneCompressResult run_scene_compress(const SceneCompressSettings& settings, const Hooks& hooks);

}  // namespace qg::study
