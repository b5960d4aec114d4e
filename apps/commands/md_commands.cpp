// compress and prepare: the MD preparation of isotropic states.
#include "commands/command.hpp"
#include "commands/progress.hpp"
#include "quasigran/analysis/packing.hpp"
#include "quasigran/io/state_io.hpp"
#include "quasigran/md/compress.hpp"
#include "quasigran/md/prepare.hpp"

#include <cstdio>
#include <filesystem>
#include <fstream>
#include <memory>

namespace qg::cli {

using nlohmann::json;
namespace fs = std::filesystem;

void add_compress_options(CLI::App* cmd, CompressArgs& a) {
  cmd->add_option("--pressure", a.pressure, "target isotropic pressure [Pa]")->check(CLI::PositiveNumber);
  cmd->add_option("--mu", a.mu, "friction coefficient during the compression (default: the state's)")
      ->check(CLI::NonNegativeNumber);
  cmd->add_option("--zeta", a.zeta, "normal damping, fraction of critical (default: the state's)")
      ->check(CLI::Range(0.0, 1.0));
  cmd->add_option("--max-steps", a.max_steps, "step budget")->check(CLI::PositiveNumber);
  cmd->add_option("--control-inertia", a.control_inertia, "largest controlled strain rate, as an inertia number")
      ->check(CLI::PositiveNumber);
  cmd->add_option("--control-gain", a.control_gain, "gain of the stress control")->check(CLI::PositiveNumber);
  cmd->add_option("--dt-safety", a.dt_safety, "time step as a fraction of sqrt(m/KN_max)")
      ->check(CLI::Range(1e-4, 0.5));
  cmd->add_flag("--ncc", a.ncc, "no contact creation: keep the initial contact list");
}

int compress_and_save(State& state, const CompressArgs& a, const std::string& out) {
  if (a.mu >= 0) state.material.mu = a.mu;
  if (a.zeta >= 0) state.material.zeta = a.zeta;
  md::Settings settings;
  settings.control_inertia = a.control_inertia;
  settings.control_gain = a.control_gain;
  settings.dt_safety = a.dt_safety;
  settings.ncc = a.ncc;
  md::RunOptions run;
  run.max_steps = a.max_steps;
  run.stop_requested = &g_stop;
  run.on_progress = cli::print_md_progress;
  const auto result = md::compress_isotropic(state, a.pressure, settings, run);
  const fs::path path(out);
  const std::string stem = (path.parent_path() / path.stem()).string();
  const bool ok = result.info.ok();
  const std::string state_path = ok ? out : stem + ".unfinished" + path.extension().string();
  write_state(state, state_path);
  md::write_history_csv(result.history, stem + ".history.csv");
  json summary = describe(state);
  summary["equilibrium"] = ok;
  summary["stopped_by_signal"] = result.info.status == Status::Stopped;
  summary["steps"] = result.info.iterations;
  summary["wall_seconds"] = result.info.seconds;
  summary["state_file"] = state_path;
  const auto& e = result.last.equilibrium;
  summary["equilibrium_criteria"] = {{"force", e.force},     {"torque", e.torque},
                                     {"kinetic", e.kinetic}, {"stress", e.stress},
                                     {"force_tol", e.force_tol}, {"kinetic_tol", e.kinetic_tol}};
  write_file_atomic(stem + ".summary.json", [&](std::ostream& o) { o << summary.dump(2) << '\n'; });
  std::fprintf(stderr, "%s after %ld steps (%.1f s): wrote %s\n",
               ok ? "equilibrium" : (result.info.status == Status::Stopped ? "stopped" : "step budget exhausted, NOT in equilibrium"),
               result.info.iterations, result.info.seconds, state_path.c_str());
  return ok ? 0 : 2;
}

// "1-5,8" -> 1 2 3 4 5 8
std::vector<std::uint64_t> parse_seeds(const std::string& text) {
  std::vector<std::uint64_t> seeds;
  std::size_t pos = 0;
  while (pos < text.size()) {
    const std::size_t comma = std::min(text.find(',', pos), text.size());
    const std::string item = text.substr(pos, comma - pos);
    const std::size_t dash = item.find('-');
    try {
      std::size_t used = 0;
      const auto first = std::stoull(item.substr(0, dash), &used);
      if (used != (dash == std::string::npos ? item.size() : dash)) throw std::invalid_argument(item);
      auto last = first;
      if (dash != std::string::npos) {
        last = std::stoull(item.substr(dash + 1), &used);
        if (used != item.size() - dash - 1 || last < first) throw std::invalid_argument(item);
      }
      for (auto s = first; s <= last; ++s) seeds.push_back(s);
    } catch (const std::logic_error&) {
      throw Error("--seeds: cannot read '" + item + "' (expected e.g. 1-5 or 1,3,7)");
    }
    pos = comma + 1;
  }
  if (seeds.empty()) throw Error("--seeds: no seed given");
  return seeds;
}

SizeDistribution parse_size_option(const std::string& text) {
  try {
    return SizeDistribution::parse(text);
  } catch (const Error& e) {
    throw Error(std::string("--size-distribution: ") + e.what());
  }
}

Command add_compress_command(CLI::App& app) {
  struct Args {
    std::string input, output;
    CompressArgs compress;
  };
  auto a = std::make_shared<Args>();
  auto* cmd = app.add_subcommand("compress", "isotropic compression to equilibrium (MD)");
  cmd->add_option("STATE", a->input, "initial state")->required();
  cmd->add_option("--out", a->output, "equilibrium state to write")->required();
  add_compress_options(cmd, a->compress);
  return {cmd, [a] {
            State state = read_state(a->input);
            return compress_and_save(state, a->compress, a->output);
          }};
}

namespace {
json prepared_to_json(char protocol, std::uint64_t seed, const md::PreparedState& r) {
  const auto& st = r.stats;
  const double P = st["pressure"].get<double>();
  return {{"protocol", std::string(1, protocol)}, {"seed", seed}, {"pressure_target", r.pressure},
          {"file", r.file}, {"equilibrium", r.equilibrium}, {"reused", r.reused},
          {"solid_fraction", st["solid_fraction"]}, {"z", st["coordination"]["z"]},
          {"z_star", st["coordination"]["z_star"]},
          {"rattler_fraction", st["coordination"]["rattler_fraction"]}, {"pressure", P},
          {"kappa", st["kappa"]}, {"kappa_paper", st["kappa_paper"]}, {"residuals", st["residuals"]},
          {"sizes", st["sizes"]}, {"size_classes", st["coordination"]["size_classes"]},
          {"steps", r.info.iterations}, {"wall_seconds", r.info.seconds}};
}

int run_prepare(const std::string& protocol, std::size_t grains, const std::string& seeds,
                const std::vector<double>& pressures, long max_steps, const std::string& sizes,
                const std::string& out) {
  if (protocol != "A" && protocol != "C")
    throw Error("--protocol: unknown protocol '" + protocol + "' (known: A, C)");
  md::PrepareOptions o;
  if (!sizes.empty()) o.sizes = parse_size_option(sizes);
  o.protocol = protocol[0];
  o.grains = grains;
  o.pressures = pressures;
  o.max_steps = max_steps;
  o.out_dir = out;
  o.stop_requested = &g_stop;
  o.on_stage = cli::print_prepare_stage;
  o.on_progress = cli::print_md_progress;
  o.md.control_inertia = 1e-2;
  std::error_code ec;
  fs::create_directories(out, ec);
  if (ec || !fs::is_directory(out)) throw Error("--out: cannot create directory '" + out + "'");
  const fs::path summary_path = fs::path(out) / "summary.json";
  json summary = json::object();
  if (fs::exists(summary_path)) {
    std::ifstream in(summary_path);
    summary = json::parse(in, nullptr, false);
    if (summary.is_discarded() || !summary.is_object()) summary = json::object();
  }
  int rc = 0;
  for (const auto seed : parse_seeds(seeds)) {
    o.seed = seed;
    for (const auto& r : md::prepare(o)) {
      const std::string name = fs::path(r.file).filename().string();
      summary[name] = prepared_to_json(o.protocol, seed, r);
      if (r.equilibrium)  // the stage is done: forget the entry of its unfinished state
        summary.erase(name.substr(0, name.size() - 6) + ".unfinished.state");
      if (!r.equilibrium) rc = 2;
    }
    write_file_atomic(summary_path.string(), [&](std::ostream& os) { os << summary.dump(2) << '\n'; });
    if (g_stop) break;
  }
  return rc;
}

}  // namespace

Command add_prepare_command(CLI::App& app) {
  struct Args {
    std::string protocol = "A", seeds = "1", out, sizes;
    std::size_t grains = 4000;
    std::vector<double> pressures{10e3, 31.6e3, 100e3, 316e3, 1e6};
    long max_steps = 3'000'000;
  };
  auto a = std::make_shared<Args>();
  auto* cmd = app.add_subcommand("prepare", "prepare isotropic states by protocol A or C, and the pressure ladder");
  cmd->add_option("--protocol", a->protocol, "A (frictionless assembly) or C (A dilated, mixed, frictional)");
  cmd->add_option("--grains", a->grains, "number of grains")->check(CLI::Range(2, 100000000));
  cmd->add_option("--seeds,--seed", a->seeds, "seeds: 3, 1-5 or 1,4,7");
  cmd->add_option("--pressures", a->pressures, "increasing pressures [Pa]")->delimiter(',')->check(CLI::PositiveNumber);
  cmd->add_option("--max-steps", a->max_steps, "step budget per compression stage")->check(CLI::PositiveNumber);
  cmd->add_option("--size-distribution", a->sizes,
                  "protocol A's gas: uniform:DMIN:DMAX or bidisperse:D1:D2:X1 [m] (default: equal spheres, 1 mm)");
  cmd->add_option("--out", a->out, "output directory")->required();
  return {cmd, [a] {
            return run_prepare(a->protocol, a->grains, a->seeds, a->pressures, a->max_steps, a->sizes, a->out);
          }};
}

}  // namespace qg::cli
