#pragma once
// The scene job `compress` (data/scenes/compress.toml): a random gas compressed to an isotropic
// equilibrium state by MD, written with its history and summary (as the `compress` command
// writes them) and a VTK view.
#include "quasigran/core/size_distribution.hpp"
#include "quasigran/core/state.hpp"
#include "quasigran/md/compress.hpp"
#include "quasigran/md/engine.hpp"
#include "quasigran/md/gas.hpp"
#include "quasigran/study/hooks.hpp"
#include "quasigran/study/md_jobs.hpp"

#include <cstdint>
#include <nlohmann/json.hpp>
#include <string>

namespace qg::study {

// The job's parameters and their defaults (the scene's keys, docs/reference/scenes.md): the gas
// command's (md::GasSettings) and the compress command's (md::CompressSettings, md::Settings),
// but for mu and zeta, which the scene sets for a frictionless, damped assembly.
struct SceneCompressSettings {
  std::size_t grains = md::GasSettings{}.grains;
  std::uint64_t seed = md::GasSettings{}.seed;
  double solid_fraction = md::GasSettings{}.solid_fraction;  // of the gas
  SizeDistribution sizes = SizeDistribution::monodisperse(md::GasSettings{}.diameter);
  double pressure = md::CompressSettings{}.pressure;    // Pa
  double mu = 0;                // friction during the compression (< 0: the gas's own)
  double zeta = 0.7;            // normal damping, fraction of critical (< 0: the gas's own)
  long max_steps = md::CompressSettings{}.max_steps;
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
