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
namespace study {
struct CompressOptions;
}
namespace cli {
// Compresses `state` in place (study::run_compress, writing OUT as `compress` does), printing
// the progress and the final line on stderr; used by compress and the scene runner. Returns 0
// at equilibrium, 2 otherwise.
int compress_and_save(State& state, const study::CompressOptions& options, const std::string& out);

// Prints a state's description (qg::describe) as text or JSON; used by info and run.
void print_info(const State& s, bool as_json);
}  // namespace cli
}  // namespace qg
