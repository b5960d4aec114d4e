#pragma once
// The scene job `triax` (data/scenes/paper/*.toml): a study of MD triaxial tests over protocols x
// seeds x pressures x inertia numbers x zeta x NCC, each from a prepared state (prepared when
// missing) or from one given state. Finished runs (CSV and summary present) are kept, so that a
// stopped study goes on where it stopped. Plotting is the caller's (scripts/plot_study.py).
#include "quasigran/core/size_distribution.hpp"
#include "quasigran/md/prepare.hpp"
#include "quasigran/md/triaxial.hpp"
#include "quasigran/study/hooks.hpp"

#include <cstdint>
#include <nlohmann/json.hpp>
#include <optional>
#include <string>
#include <vector>

namespace qg::study {

// The study's parameters and their defaults (the scene's keys, docs/reference/scenes.md).
struct TriaxStudySettings {
  std::string title;                 // of the plots; empty: the `out` folder's name
  std::string scene;                 // the scene file, recorded in index.json
  std::string state;                 // non-empty: every run starts from this state
  std::vector<char> protocols{'A'};  // 'A', 'C'
  std::vector<std::uint64_t> seeds{1};
  std::vector<double> pressures{100e3};
  std::vector<double> inertia{md::TriaxialSettings{}.inertia};
  std::vector<double> zeta{0.7};
  std::vector<bool> ncc{false};
  double mu = 0.3;                   // friction during the tests
  double strain_max = md::TriaxialSettings{}.strain_max;
  std::vector<double> reverse_at;
  double control_bandwidth = md::TriaxialSettings{}.control_bandwidth;
  // Prepared states: where they go, their grains and sizes, the ladder, the step budget.
  std::string states = "results/states";
  std::size_t grains = md::PrepareSettings{}.grains;
  SizeDistribution sizes = md::PrepareSettings{}.sizes;
  std::vector<double> ladder = md::PrepareSettings{}.pressures;
  long prepare_max_steps = md::PrepareSettings{}.max_steps;
  std::string out = "results/study";
  bool plot_rescaled = false;
  std::optional<double> plot_strain_max;  // unset: strain_max
};

// One triaxial test of a study.
struct TriaxRun {
  char protocol = 'A';
  std::uint64_t seed = 0;
  double pressure = 0, inertia = 0, zeta = 0;
  bool ncc = false;
  std::string source;  // the settings' `state` file stem, when they give one
  // "A-1-100000-I0.001-zeta0.7[-ncc]", or "<source>-I0.001-zeta0.7[-ncc]".
  std::string name() const;
};

// The study's runs, in the order they run: protocols, seeds, pressures, inertia, zeta, ncc
// (outermost first). With a `state`, that state replaces protocols x seeds x pressures (one run
// per inertia x zeta x ncc, protocol 'A', seed and pressure 0). Throws Error on a protocol other
// than A or C.
std::vector<TriaxRun> study_runs(const TriaxStudySettings& s);

// The preparation ladder up to `pressure`: the ladder's pressures <= pressure, which must end at
// `pressure` (to 1e-9 relative); throws Error otherwise ("... is not on the preparation ladder").
std::vector<double> ladder_to(const std::vector<double>& ladder, double pressure);

struct TriaxStudyResult {
  nlohmann::json index;      // OUT/index.json: title, scene, plot_rescaled, plot_strain_max, runs
  std::string index_path;
  std::size_t runs = 0;      // in the study
  std::size_t done = 0;      // with results (index["runs"].size())
  bool stopped = false;      // Hooks::stop was raised: rerun to go on
};

// Runs the study: OUT/runs/NAME.csv and NAME.summary.json per run, OUT/index.json. Progress
// events (events.hpp): stage "study" (events "run", "kept", "preparing"), "prepare",
// "triax".
TriaxStudyResult run_triax_study(const TriaxStudySettings& s, const Hooks& hooks);

}  // namespace qg::study
