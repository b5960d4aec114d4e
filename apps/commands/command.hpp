#pragma once
// Each subcommand of `quasigran` lives in its own file under apps/commands/ and registers itself
// with `add_<name>_command(app)`: it adds its CLI11 subcommand and returns the action to run
// when that subcommand was chosen. Errors are thrown as exceptions; main() prints them as
// "quasigran: error: ..." and exits 1. Exit status 2 means "ran, but did not reach its goal"
// (e.g. a step budget ran out before equilibrium).
#include "quasigran/core/size_distribution.hpp"

#include <CLI/CLI.hpp>

#include <atomic>
#include <cstdint>
#include <functional>
#include <vector>
#include <string>

namespace qg::cli {

// The action of one subcommand: its exit status.
using Action = std::function<int()>;
struct Command {
  CLI::App* app = nullptr;
  Action run;
};

// "1-5,8" -> 1 2 3 4 5 8; throws Error naming the bad item.
std::vector<std::uint64_t> parse_seeds(const std::string& text);

// --size-distribution's value (qg::SizeDistribution::parse); throws Error naming the option.
SizeDistribution parse_size_option(const std::string& text);

// Raised by SIGINT/SIGTERM: long runs poll it, stop at their next check and save what they have.
extern std::atomic<bool> g_stop;

Command add_info_command(CLI::App& app);
Command add_gas_command(CLI::App& app);
Command add_compress_command(CLI::App& app);
Command add_convert_command(CLI::App& app);
Command add_prepare_command(CLI::App& app);
Command add_run_command(CLI::App& app);
Command add_triax_command(CLI::App& app);
Command add_indeterminacy_command(CLI::App& app);
Command add_capacity_command(CLI::App& app);
Command add_moduli_command(CLI::App& app);
Command add_static_command(CLI::App& app);
Command add_export_lammps_command(CLI::App& app);
Command add_import_lammps_command(CLI::App& app);

}  // namespace qg::cli

namespace qg {
struct State;
namespace cli {
// Options of an isotropic MD compression, shared by `compress` and the scene runner.
struct CompressArgs {
  double pressure = 100e3;
  double mu = -1, zeta = -1;
  long max_steps = 2'000'000;
  double control_inertia = 1e-3, control_gain = 0.5, dt_safety = 0.1;
  bool ncc = false;
};
void add_compress_options(CLI::App* cmd, CompressArgs& a);
// Compresses `state` in place; writes OUT (or OUT's stem + .unfinished when the budget ran out),
// a history CSV and a JSON summary next to it. Returns 0 at equilibrium, 2 otherwise.
int compress_and_save(State& state, const CompressArgs& a, const std::string& out);

// Prints a state's description (qg::describe) as text or JSON; used by info and run.
void print_info(const State& s, bool as_json);
}  // namespace cli
}  // namespace qg
