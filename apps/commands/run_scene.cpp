// run SCENE: a study described by a scene file (data/scenes/*.scene), run end to end.
//   job compress  a random gas compressed to an isotropic equilibrium state (the default scene)
//   job triax     MD triaxial tests over protocols x seeds x pressures x I x zeta x NCC, from
//                 prepared states (prepared first when missing), with CSVs, an index and plots.
// Runs whose results exist are not run again: a study can be stopped and restarted.
#include "commands/command.hpp"
#include "quasigran/analysis/packing.hpp"
#include "quasigran/io/scene.hpp"
#include "quasigran/io/state_io.hpp"
#include "quasigran/md/gas.hpp"
#include "quasigran/md/prepare.hpp"
#include "quasigran/md/triaxial.hpp"

#include <algorithm>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <memory>

namespace qg::cli {

namespace fs = std::filesystem;
using nlohmann::json;

namespace {

int run_compress_scene(const Scene& scene) {
  scene.require_known({"job", "grains", "seed", "solid_fraction", "diameter", "pressure", "mu",
                       "zeta", "max_steps", "control_inertia", "out"});
  const long n = scene.integer("grains", 500);
  if (n < 2) throw Error(scene.path() + ": 'grains' must be at least 2");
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

// One triaxial test of a study.
struct TriaxRun {
  char protocol;
  std::uint64_t seed;
  double pressure, inertia, zeta;
  bool ncc;
  std::string source;  // the scene's `state` file stem, when it gives one
  std::string name() const {
    char buf[160];
    if (source.empty())
      std::snprintf(buf, sizeof buf, "%c-%llu-%g-I%g-zeta%g%s", protocol, static_cast<unsigned long long>(seed),
                    pressure, inertia, zeta, ncc ? "-ncc" : "");
    else
      std::snprintf(buf, sizeof buf, "%s-I%g-zeta%g%s", source.c_str(), inertia, zeta, ncc ? "-ncc" : "");
    return buf;
  }
};

// The state a run starts from: the scene's `state`, or the prepared state of the protocol, seed
// and pressure (its ladder is prepared when missing).
std::string ensure_state(const Scene& scene, char protocol, std::uint64_t seed, double pressure) {
  if (scene.has("state")) return scene.text("state", "");
  const fs::path dir = scene.text("states", "results/states");
  const fs::path file = dir / md::state_file_name(protocol, seed, pressure);
  if (fs::exists(file)) return file.string();
  md::PrepareOptions o;
  o.protocol = protocol;
  o.seed = seed;
  o.grains = static_cast<std::size_t>(scene.integer("grains", 4000));
  o.out_dir = dir.string();
  o.stop_requested = &g_stop;
  o.md.control_inertia = 1e-2;
  o.max_steps = scene.integer("prepare_max_steps", 3'000'000);
  o.pressures.clear();
  for (const double p : scene.numbers("ladder", {10e3, 31.6e3, 100e3, 316e3, 1e6}))
    if (p <= pressure * (1 + 1e-12)) o.pressures.push_back(p);
  if (o.pressures.empty() || std::abs(o.pressures.back() / pressure - 1) > 1e-9)
    throw Error(scene.path() + ": pressure " + std::to_string(pressure) + " is not on the preparation ladder");
  fs::create_directories(dir);
  std::fprintf(stderr, "study: preparing %s (protocol %c, seed %llu, %zu grains)\n", file.c_str(), protocol,
               static_cast<unsigned long long>(seed), o.grains);
  const auto prepared = md::prepare(o);
  if (prepared.empty() || !prepared.back().equilibrium || !fs::exists(file))
    throw Error("study: preparation of " + file.string() + " did not reach equilibrium (rerun to resume)");
  return file.string();
}

int run_triax_scene(const Scene& scene) {
  scene.require_known({"job", "title", "state", "grains", "seeds", "protocols", "pressures", "inertia", "zeta", "ncc",
                       "mu", "strain_max", "reverse_at", "states", "ladder", "prepare_max_steps",
                       "out", "plot_rescaled", "plot_strain_max", "control_bandwidth"});
  if (scene.has("state") && !fs::exists(scene.text("state", "")))
    throw Error(scene.where("state") + ": no such state file '" + scene.text("state", "") + "'");
  const fs::path out = scene.text("out", "results/study");
  fs::create_directories(out / "runs");
  std::vector<TriaxRun> runs;
  const auto seeds = parse_seeds(scene.text("seeds", "1"));
  // With a `state`, that one state replaces the protocols x seeds x pressures product.
  const std::string source = scene.has("state") ? fs::path(scene.text("state", "")).stem().string() : "";
  const auto protocols = source.empty() ? scene.list("protocols", {"A"}) : std::vector<std::string>{"A"};
  const auto ncc_list = scene.list("ncc", {"no"});
  for (const auto& p : protocols) {
    if (p != "A" && p != "C") throw Error(scene.path() + ": unknown protocol '" + p + "' (known: A, C)");
    for (const auto seed : source.empty() ? seeds : std::vector<std::uint64_t>{0})
      for (const double P : source.empty() ? scene.numbers("pressures", {100e3}) : std::vector<double>{0.0})
        for (const double I : scene.numbers("inertia", {1e-3}))
          for (const double zeta : scene.numbers("zeta", {0.7}))
            for (const auto& ncc : ncc_list) {
              if (ncc != "yes" && ncc != "no") throw Error(scene.path() + ": 'ncc' items are yes or no");
              runs.push_back({p[0], seed, P, I, zeta, ncc == "yes", source});
            }
  }
  md::TriaxialOptions test;
  test.strain_max = scene.number("strain_max", 0.05);
  test.reverse_at = scene.numbers("reverse_at", {});
  test.control_bandwidth = scene.number("control_bandwidth", test.control_bandwidth);
  test.stop_requested = &g_stop;
  const double mu = scene.number("mu", 0.3);

  json index = json::array();
  int done = 0;
  for (const auto& run : runs) {
    if (g_stop) break;
    const std::string name = run.name();
    const fs::path csv = out / "runs" / (name + ".csv"), summary_path = out / "runs" / (name + ".summary.json");
    json summary;
    if (fs::exists(csv) && fs::exists(summary_path)) {
      std::ifstream in(summary_path);
      summary = json::parse(in);
      std::fprintf(stderr, "study: [%d/%zu] %s: results exist, kept\n", ++done, runs.size(), name.c_str());
    } else {
      const std::string state_file = ensure_state(scene, run.protocol, run.seed, run.pressure);
      State state = read_state(state_file);
      state.material.mu = mu;
      state.material.zeta = run.zeta;
      std::fprintf(stderr, "study: [%d/%zu] %s from %s\n", ++done, runs.size(), name.c_str(), state_file.c_str());
      md::Settings settings;
      settings.ncc = run.ncc;
      test.inertia = run.inertia;
      test.pressure = 0;
      const md::TriaxialResult r = md::run_triaxial(state, test, settings);
      if (r.end_reason == "stopped") break;
      summary = r.summary();
      summary["state"] = state_file;
      summary["grains"] = state.grains.size();
      const json stats = describe(read_state(state_file));
      summary["initial"] = {{"solid_fraction", stats["solid_fraction"]}, {"z_star", stats["coordination"]["z_star"]},
                            {"kappa", stats["kappa"]}};
      md::write_triaxial_csv(r.rows, csv.string());
      write_file_atomic(summary_path.string(), [&](std::ostream& o) { o << summary.dump(2) << '\n'; });
    }
    index.push_back({{"name", name}, {"protocol", std::string(1, run.protocol)}, {"seed", run.seed},
                     {"pressure", run.pressure}, {"inertia", run.inertia}, {"zeta", run.zeta},
                     {"ncc", run.ncc}, {"csv", fs::relative(csv, out).string()}, {"summary", summary}});
  }
  const json study = {{"title", scene.text("title", out.filename().string())}, {"scene", scene.path()},
                      {"plot_rescaled", scene.flag("plot_rescaled", false)},
                      {"plot_strain_max", scene.number("plot_strain_max", test.strain_max)}, {"runs", index}};
  const std::string index_path = (out / "index.json").string();
  write_file_atomic(index_path, [&](std::ostream& o) { o << study.dump(2) << '\n'; });
  if (g_stop) {
    std::fprintf(stderr, "study: stopped; %zu of %zu runs done (run the scene again to go on)\n", index.size(), runs.size());
    return 2;
  }
  const std::string plot = std::string(QG_SCRIPTS_DIR) + "/plot_study.py '" + index_path + "'";
  if (std::system(plot.c_str()) != 0)
    std::fprintf(stderr, "study: warning: plotting failed (%s); the CSVs are complete\n", plot.c_str());
  std::fprintf(stderr, "study: %zu runs; index %s\n", index.size(), index_path.c_str());
  return 0;
}

int run_scene(const std::string& path) {
  const Scene scene = Scene::read(path);
  const std::string job = scene.text("job", "compress");
  if (job == "compress") return run_compress_scene(scene);
  if (job == "triax") return run_triax_scene(scene);
  throw Error(path + ": unknown job '" + job + "' (known: compress, triax)");
}

}  // namespace

Command add_run_command(CLI::App& app) {
  auto input = std::make_shared<std::string>();
  auto* cmd = app.add_subcommand("run", "run a scene file end to end");
  cmd->add_option("SCENE", *input, "scene file (data/scenes/*.scene)")->required();
  return {cmd, [input] { return run_scene(*input); }};
}

}  // namespace qg::cli
