#pragma once
// Sample preparation (SPEC §4): protocols A and C and the pressure ladder.
#include "quasigran/core/size_distribution.hpp"
#include "quasigran/md/compress.hpp"
#include "quasigran/md/gas.hpp"
#include "quasigran/md/run.hpp"

#include <atomic>
#include <nlohmann/json.hpp>
#include <cstdint>
#include <functional>
#include <string>
#include <vector>

namespace qg::md {

// One stage of prepare, reported through PrepareSettings::on_stage before it runs.
struct PrepareStage {
  enum class Kind {
    Gas,          // protocol A: the random gas is drawn (grains)
    Mixed,        // protocol C: the A state has been mixed (collisions_per_grain reached)
    Compressing,  // a compression to `pressure` with friction `mu` starts (resumed or not)
  };
  Kind kind = Kind::Compressing;
  char protocol = 'A';
  std::uint64_t seed = 0;
  std::size_t grains = 0;
  double collisions_per_grain = 0;
  double pressure = 0, mu = 0;
  bool resumed = false;
};

// The stage's line, as the CLI prints it on stderr:
// "prepare A seed 1: compressing to 10000 Pa (mu = 0)" (no newline).
std::string format_prepare_stage(const PrepareStage& s);

// The MD settings of the assembly: Settings{} with the rate cap at I = 1e-2 while the pressure is
// far from its target (the compressions settle at kSettleInertia, compress.hpp).
inline Settings assembly_md_settings() {
  Settings s;
  s.control_inertia = 1e-2;
  return s;
}

struct PrepareSettings {
  char protocol = 'A';                  // 'A' or 'C'
  std::size_t grains = 4000;
  std::uint64_t seed = 1;
  std::vector<double> pressures{10e3, 31.6e3, 100e3, 316e3, 1e6};
  Material material{};                  // the glass of SPEC §1, mu = 0.3: what every state carries
  SizeDistribution sizes = SizeDistribution::monodisperse(GasSettings{}.diameter);  // protocol A's gas
  double assembly_zeta = 0.7;           // normal damping while compressing
  double gas_solid_fraction = GasSettings{}.solid_fraction;  // protocol A's starting gas
  double mixing_dilation = 1.005;       // protocol C: homothetic dilation of the A state
  double collisions_per_grain = 50;     // protocol C: mixing length
  Settings md = assembly_md_settings();  // control gain, rate cap, time step rule
  long max_steps = 3'000'000;           // per compression stage
  std::string out_dir = ".";
  const std::atomic<bool>* stop_requested = nullptr;
  // Reports (unset: none; the library prints nothing): each stage as it starts, and the
  // compressions' progress every progress_seconds (RunSettings::on_progress).
  std::function<void(const PrepareStage&)> on_stage;
  double progress_seconds = 5.0;
  std::function<void(const Progress&)> on_progress;
};

struct PreparedState {
  double pressure = 0;
  std::string file;          // the equilibrium state, or the .unfinished one
  bool equilibrium = false;  // file is the equilibrium state (info.ok())
  bool reused = false;       // found on disk from an earlier run
  // The stage's compression (CompressResult::info); a reused stage: Success, 0 steps.
  SolverInfo info;
  nlohmann::json stats;      // describe() of the state
};

// Name of a prepared state: DIR/<protocol>-<seed>-<pressure>.state (pressure in Pa, %g).
std::string state_file_name(char protocol, std::uint64_t seed, double pressure);

// Runs the protocol and the ladder. Stages whose equilibrium state exists in out_dir are read
// back instead of recomputed (after checking that their size distribution is the options'); an
// .unfinished state of a stage is resumed. Stops at the first
// stage that does not reach equilibrium. Writes per stage a .history.csv next to the state.
std::vector<PreparedState> prepare(const PrepareSettings& options);

// Protocol C's mixing: frictionless, undamped gas in a fixed cell, random velocities (seeded),
// run until the mean number of collisions per grain (2 x created contacts / N) reaches `target`.
// Returns the collisions per grain reached. Velocities are zeroed at the end.
double mix_elastic_gas(State& state, double target, std::uint64_t seed);

}  // namespace qg::md
