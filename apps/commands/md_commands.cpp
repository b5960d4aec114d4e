// compress and prepare: the MD preparation of isotropic states (the jobs: study/md_jobs.hpp).
#include "commands/command.hpp"
#include "commands/md_options.hpp"
#include "quasigran/study/events.hpp"
#include "quasigran/core/state.hpp"
#include "quasigran/io/state_io.hpp"

#include <cstdio>
#include <memory>

namespace qg::cli {

using nlohmann::json;

std::vector<std::uint64_t> parse_seeds(const std::string& text) { return study::parse_seeds(text); }

SizeDistribution parse_size_option(const std::string& text) { return study::parse_size_option(text); }

// The stderr lines of the compress and prepare events (md_jobs.hpp), in md::format_*'s words.
void print_md_event(const json& e) {
  const std::string kind = e.value("kind", "");
  if (kind == "progress")
    std::fprintf(stderr, "%s\n", md::format_progress(study::events::md_progress_of(e)).c_str());
  else if (kind == "stage")
    std::fprintf(stderr, "%s\n", md::format_prepare_stage(study::events::prepare_stage_of(e)).c_str());
}

int compress_and_save(State& state, const study::CompressOptions& options, const std::string& out) {
  study::CompressOptions o = options;
  o.out = out;
  auto r = study::run_compress(std::move(state), o, {print_md_event, &g_stop});
  state = std::move(r.state);
  const bool ok = r.md.info.ok();
  std::fprintf(stderr, "%s after %ld steps (%.1f s): wrote %s\n",
               ok ? "equilibrium" : (r.md.info.status == Status::Stopped ? "stopped" : "step budget exhausted, NOT in equilibrium"),
               r.md.info.iterations, r.md.info.seconds, r.state_file.c_str());
  return r.exit_status;
}

Command add_compress_command(CLI::App& app) {
  struct Args {
    std::string input;
    study::CompressOptions compress;
  };
  auto a = std::make_shared<Args>();
  auto* cmd = app.add_subcommand("compress", "isotropic compression to equilibrium (MD)");
  cmd->add_option("STATE", a->input, "initial state")->required();
  cmd->add_option("--out", a->compress.out, "equilibrium state to write (required)");
  add_compress_options(cmd, a->compress);
  return {cmd, [a] {
            State state = read_state(a->input);
            return compress_and_save(state, a->compress, a->compress.out);
          }};
}

Command add_prepare_command(CLI::App& app) {
  auto a = std::make_shared<study::PrepareOptions>();
  auto* cmd = app.add_subcommand("prepare", "prepare isotropic states by protocol A or C, and the pressure ladder");
  add_prepare_options(cmd, *a);
  cmd->add_option("--out", a->out, "output directory (required)");
  return {cmd, [a] { return study::run_prepare(*a, {print_md_event, &g_stop}).exit_status; }};
}

}  // namespace qg::cli
