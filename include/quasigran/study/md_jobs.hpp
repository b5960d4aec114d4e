#pragma once
// The MD commands as library jobs: what `quasigran gas|compress|prepare|triax` runs, and what the
// Python module's functions of the same names call. Each job takes an <Name>Options whose fields
// are the command's long options (--strain-max -> strain_max), with the defaults of the solver's
// own settings (md::Settings, md::GasSettings, md::CompressSettings, md::PrepareSettings,
// md::TriaxialSettings: the one place defaults live), writes OUT and its companions exactly as
// the command does (an `.unfinished` state when a budget runs out or the run is stopped), reports
// progress and polls the stop flag through Hooks, and returns what the command prints: the JSON
// summary (its --json output / .json file) and its CSV's columns. The job prints nothing; the
// command turns the progress events and the result into its stderr lines.
//
// Each job checks its options before it runs: a bad value is a qg::Error naming the option,
// "--strain-max: value must be in [1e-09, 0.5] (got 0.6)", the one message the CLI and Python
// give (the CLI's parser only reads the words).
//
// Progress events (Hooks::on_progress), one JSON object each, "stage" naming the job and "kind"
// the event:
//   compress / prepare  kind "progress": md::Progress (steps, time, wall_seconds, steps_per_second,
//                       pressure, solid_fraction, contacts, equilibrium {force, torque, kinetic,
//                       stress}), every 5 s of an MD compression;
//   prepare             kind "stage": md::PrepareStage (kind "gas" | "mixed" | "compressing",
//                       protocol, seed, grains, collisions_per_grain, pressure, mu, resumed);
//   triax               kind "warning" (the initial state is not in equilibrium: max_force),
//                       "start" (md::TriaxialStart), "progress" (md::TriaxialProgress), "snapshot"
//                       (a saved state: file, eps_a, q_over_P, max_force and, with
//                       relax_saved_states, relaxed {converged, steps, q_over_P, max_force}).
#include "quasigran/core/size_distribution.hpp"
#include "quasigran/core/state.hpp"
#include "quasigran/md/compress.hpp"
#include "quasigran/md/gas.hpp"
#include "quasigran/md/prepare.hpp"
#include "quasigran/md/triaxial.hpp"
#include "quasigran/study/hooks.hpp"
#include "quasigran/study/table.hpp"

#include <nlohmann/json.hpp>

#include <cstdint>
#include <optional>
#include <string>
#include <vector>

namespace qg::study {

// What every job returns besides its solver's own result.
struct JobResult {
  State state;                                       // the final state
  nlohmann::json summary = nlohmann::json::object();  // the command's JSON, key for key
  Table records;                                     // the command's CSV, column for column
  int exit_status = 0;  // the command's: 0 goal reached, 2 not (budget ran out, stopped, sample lost)
};

// gas: a random non-overlapping gas (md::random_gas). No summary, no records.
struct GasOptions {
  std::size_t grains = md::GasSettings{}.grains;
  double solid_fraction = md::GasSettings{}.solid_fraction;
  std::uint64_t seed = md::GasSettings{}.seed;
  // Equal spheres of this diameter (unset: md::GasSettings::diameter); excludes size_distribution.
  std::optional<double> diameter;
  std::string size_distribution;   // SizeDistribution's text form; "" = equal spheres
  std::string out;                // the state file (any write_state format); "" = not written
};
JobResult run_gas(const GasOptions& o, const Hooks& hooks = {});

// compress: isotropic compression to equilibrium (md::compress_isotropic).
struct CompressOptions {
  double pressure = md::CompressSettings{}.pressure;
  std::optional<double> mu, zeta;  // unset: the state's
  long max_steps = md::CompressSettings{}.max_steps;
  double control_inertia = md::Settings{}.control_inertia;
  double control_gain = md::Settings{}.control_gain;
  double dt_safety = md::Settings{}.dt_safety;
  bool ncc = md::Settings{}.ncc;
  std::string out;  // required
};
struct CompressJobResult : JobResult {
  md::CompressResult md;
  std::string state_file;  // out, or its stem + ".unfinished" + extension
};
// Compresses `state`; writes the state (out or the .unfinished one), STEM.history.csv (the
// records) and STEM.summary.json (the summary: describe() of the final state and the run).
CompressJobResult run_compress(State state, const CompressOptions& o, const Hooks& hooks = {});

// prepare: protocol A or C and the pressure ladder (md::prepare), for each seed.
struct PrepareOptions {
  std::string protocol = std::string(1, md::PrepareSettings{}.protocol);
  std::size_t grains = md::PrepareSettings{}.grains;
  std::string seeds = std::to_string(md::PrepareSettings{}.seed);  // "3", "1-5" or "1,4,7"
  std::vector<double> pressures = md::PrepareSettings{}.pressures;
  long max_steps = md::PrepareSettings{}.max_steps;
  std::string size_distribution;  // protocol A's gas; "" = equal spheres of 1 mm
  std::string out;                // the directory, required
};
struct PrepareJobResult : JobResult {
  std::vector<md::PreparedState> prepared;  // this run's stages, seed after seed
};
// Runs the seeds in turn (stopping after the one being run when hooks.stop is raised); the
// summary is OUT/summary.json as rewritten after each seed (earlier runs' entries kept); the
// state is the last stage's; no records (each stage's history CSV lies beside its state).
PrepareJobResult run_prepare(const PrepareOptions& o, const Hooks& hooks = {});

// triax: the MD triaxial test (md::run_triaxial) with its snapshots.
struct TriaxOptions {
  double inertia = md::TriaxialSettings{}.inertia;
  double strain_max = md::TriaxialSettings{}.strain_max;
  std::vector<double> reverse_at;
  double pressure = md::TriaxialSettings{}.pressure;  // 0: the state's mean stress
  std::optional<double> zeta, mu;                    // unset: the state's
  bool ncc = md::Settings{}.ncc;
  double record_strain = md::TriaxialSettings{}.record_strain;
  double control_bandwidth = md::TriaxialSettings{}.control_bandwidth;
  long max_steps = md::TriaxialSettings{}.max_steps;
  std::string out = "triax.csv";  // the summary goes to OUT's stem + .summary.json
  std::string state_out;          // "": the final state is not written
  std::string state_at_reversal;  // PREFIX of the reversal snapshots
  double save_states_every = md::TriaxialSettings{}.snapshot_every;
  std::vector<double> save_states_at;
  std::string save_states_prefix;
  long relax_saved_states = 0;    // > 0: also write relaxed copies of the snapshots (max MD steps)
};
struct TriaxJobResult : JobResult {
  md::TriaxialResult md;
};
// `input` is the state's file name as the summary records it ("input"); the state is taken as
// given. Checks the options and that the outputs can be written before the run.
TriaxJobResult run_triax(State state, const std::string& input, const TriaxOptions& o, const Hooks& hooks = {});

// The CSVs as tables: compress's history (time,solid_fraction,pressure,z,kinetic_energy, as
// md::write_history_csv) and triax's rows (time,eps_a,...,inertia_number,branch, as
// md::write_triaxial_csv), byte for byte.
Table history_table(const std::vector<md::HistoryRow>& rows);
Table triaxial_table(const std::vector<md::TriaxialRow>& rows);

// "1-5,8" -> 1 2 3 4 5 8; Error "--seeds: ..." naming the bad item.
std::vector<std::uint64_t> parse_seeds(const std::string& text);
// SizeDistribution::parse, its Error prefixed with "--size-distribution: ".
SizeDistribution parse_size_option(const std::string& text);

// The progress events (study/events.hpp) are events::md_progress (stage "compress", "prepare"),
// events::prepare_stage, events::triaxial_start and events::triaxial_progress.

}  // namespace qg::study
