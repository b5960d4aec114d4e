// run SCENE: a study described by a scene file (data/scenes/*.scene), run end to end.
//   job compress  a random gas compressed to an isotropic equilibrium state (the default scene)
//   job triax     MD triaxial tests over protocols x seeds x pressures x I x zeta x NCC, from
//                 prepared states (prepared first when missing), with CSVs, an index and plots.
// Runs whose results exist are not run again: a study can be stopped and restarted.
#include "commands/command.hpp"
#include "commands/progress.hpp"
#include "quasigran/analysis/packing.hpp"
#include "quasigran/io/path_output.hpp"
#include "quasigran/io/scene.hpp"
#include "quasigran/io/state_io.hpp"
#include "quasigran/md/gas.hpp"
#include "quasigran/md/prepare.hpp"
#include "quasigran/md/triaxial.hpp"
#include "quasigran/statics/incremental.hpp"
#include "quasigran/statics/moduli.hpp"
#include "quasigran/study/md_jobs.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <memory>

namespace qg::cli {

namespace fs = std::filesystem;
using nlohmann::json;

namespace {

// The scene's `size_distribution` (SizeDistribution's text form), else equal spheres of
// `diameter` (1 mm).
SizeDistribution scene_sizes(const Scene& scene) {
  if (!scene.has("size_distribution")) return SizeDistribution::monodisperse(scene.number("diameter", 1e-3));
  try {
    return SizeDistribution::parse(scene.text("size_distribution", ""));
  } catch (const Error& e) {
    throw Error(scene.where("size_distribution") + ": " + e.what());
  }
}

int run_compress_scene(const Scene& scene) {
  scene.require_known({"job", "grains", "seed", "solid_fraction", "diameter", "size_distribution", "pressure",
                       "mu", "zeta", "max_steps", "control_inertia", "out"});
  const long n = scene.integer("grains", 500);
  if (n < 2) throw Error(scene.path() + ": 'grains' must be at least 2");
  const fs::path out = fs::path(scene.text("out", "results/default"));
  fs::create_directories(out);
  if (scene.has("diameter") && scene.has("size_distribution"))
    throw Error(scene.where("size_distribution") + ": give either 'diameter' or 'size_distribution'");
  State state = md::random_gas(static_cast<std::size_t>(n), scene.number("solid_fraction", 0.3),
                               static_cast<std::uint64_t>(scene.integer("seed", 1)), scene_sizes(scene));
  study::CompressOptions a;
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
  o.sizes = scene_sizes(scene);
  o.out_dir = dir.string();
  o.stop_requested = &g_stop;
  o.on_stage = print_prepare_stage;
  o.on_progress = print_md_progress;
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
  scene.require_known({"job", "title", "state", "grains", "size_distribution", "seeds", "protocols", "pressures",
                       "inertia", "zeta", "ncc",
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
  test.on_start = print_triaxial_start;
  test.on_progress = print_triaxial_progress;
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
      if (r.end == md::TriaxialEnd::Stopped) break;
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

// q/P of the first loading branch of an MD test at axial strain e (linear interpolation); NaN past it.
double md_q_at(const std::vector<md::TriaxialRow>& rows, double e) {
  for (std::size_t k = 1; k < rows.size() && rows[k].branch == 0; ++k)
    if (rows[k - 1].eps_a <= e && e <= rows[k].eps_a && rows[k].eps_a > rows[k - 1].eps_a) {
      const double t = (e - rows[k - 1].eps_a) / (rows[k].eps_a - rows[k - 1].eps_a);
      return rows[k - 1].q_over_p + t * (rows[k].q_over_p - rows[k - 1].q_over_p);
    }
  return std::nan("");
}

// The static solver's regime I prediction on one state beside its MD NCC cross-check: both paths,
// E_m from `moduli` against MD's initial slope, the largest difference in q/P at equal eps_a.
int run_static_vs_md_scene(const Scene& scene) {
  scene.require_known({"job", "state", "q_max", "dq", "inertia", "zeta", "out"});
  const std::string state_file = scene.text("state", "data/states/A-1-100000.state");
  const fs::path out = scene.text("out", "results/default");
  fs::create_directories(out);
  const State initial = read_state(state_file);

  statics::ModuliSettings ms;
  ms.strains = statics::StrainDofs::Diagonal;
  statics::ModuliSolver moduli(ms);
  moduli.compute(initial);
  if (!moduli.info().ok()) throw Error("moduli: the condensation failed on " + state_file);
  const double E_m = moduli.result().exact.E_m;

  statics::PathSettings ps;
  ps.q_max = scene.number("q_max", 0.8);
  ps.dq = scene.number("dq", 0.05);
  ps.stop_requested = &g_stop;
  ps.on_progress = print_path_progress;
  std::fprintf(stderr, "static: %s to q/P = %g in steps of %g\n", state_file.c_str(), ps.q_max, ps.dq);
  const statics::PathResult path = statics::StaticPath(ps).run(initial);
  write_path_csv(path, (out / "static.csv").string());

  State md_state = initial;
  md_state.material.zeta = scene.number("zeta", 0.7);
  md::Settings settings;
  settings.ncc = true;
  md::TriaxialOptions test;
  test.inertia = scene.number("inertia", 1e-5);
  test.strain_max = 1.05 * path.records.back().eps_a;
  test.stop_requested = &g_stop;
  test.on_start = print_triaxial_start;
  test.on_progress = print_triaxial_progress;
  std::fprintf(stderr, "MD NCC: I = %g to eps_a = %.4g\n", test.inertia, test.strain_max);
  const md::TriaxialResult md_run = md::run_triaxial(md_state, test, settings);
  md::write_triaxial_csv(md_run.rows, (out / "md_ncc.csv").string());
  const nlohmann::json md_summary = md_run.summary();

  double worst = 0, worst_at = 0;
  for (const auto& rec : path.records) {
    const double q_md = md_q_at(md_run.rows, rec.eps_a);
    if (std::isfinite(q_md) && std::abs(q_md - rec.q_over_P) > worst) worst = std::abs(q_md - rec.q_over_P), worst_at = rec.q_over_P;
  }
  const double e_md = md_summary["initial_tangent_modulus"].is_number() ? md_summary["initial_tangent_modulus"].get<double>() : std::nan("");
  const json report = {{"state", state_file},
                       {"static", {{"end", statics::to_string(path.end)}, {"reason", path.reason}, {"q_over_P_end", path.q_end},
                                   {"eps_a_end", path.records.back().eps_a}, {"eps_v_end", path.records.back().eps_v},
                                   {"increments", path.records.size() - 1}, {"seconds", path.seconds}}},
                       {"md_ncc", {{"inertia", test.inertia}, {"steps", md_run.steps}, {"seconds", md_run.wall_seconds},
                                   {"initial_tangent_modulus", md_summary["initial_tangent_modulus"]}}},
                       {"E_m_static", E_m},
                       {"E_m_over_md_initial_slope", E_m / e_md},
                       {"max_abs_q_over_P_difference", worst},
                       {"at_q_over_P", worst_at}};
  write_file_atomic((out / "static_vs_md.json").string(), [&](std::ostream& o) { o << report.dump(2) << '\n'; });
  const std::string plot = std::string(QG_SCRIPTS_DIR) + "/plot_static_vs_md.py '" + out.string() + "'";
  if (std::system(plot.c_str()) != 0) std::fprintf(stderr, "warning: plotting failed (%s)\n", plot.c_str());
  std::printf("state            %s\n", state_file.c_str());
  std::printf("static solver    %s at q/P = %.4f: eps_a %.5g, eps_v %.5g, %zu increments, %.1f s\n",
              statics::to_string(path.end), path.q_end, path.records.back().eps_a, path.records.back().eps_v,
              path.records.size() - 1, path.seconds);
  std::printf("MD NCC           I = %g, %ld steps, %.1f s\n", test.inertia, md_run.steps, md_run.wall_seconds);
  std::printf("E_m              %.5g MPa (moduli) vs %.5g MPa (MD initial slope): ratio %.4f\n", E_m / 1e6, e_md / 1e6, E_m / e_md);
  std::printf("agreement        max |q/P static - q/P MD| = %.4f (at q/P = %.3f) over the static path\n", worst, worst_at);
  std::printf("figure           %s\n", (out / "static_vs_md.png").c_str());
  return path.end == statics::PathEnd::ReachedQmax ? 0 : 2;
}

int run_scene(const std::string& path) {
  const Scene scene = Scene::read(path);
  const std::string job = scene.text("job", "compress");
  if (job == "compress") return run_compress_scene(scene);
  if (job == "triax") return run_triax_scene(scene);
  if (job == "static_vs_md") return run_static_vs_md_scene(scene);
  throw Error(path + ": unknown job '" + job + "' (known: compress, triax, static_vs_md)");
}

}  // namespace

Command add_run_command(CLI::App& app) {
  auto input = std::make_shared<std::string>();
  auto* cmd = app.add_subcommand("run", "run a scene file end to end");
  cmd->add_option("SCENE", *input, "scene file (data/scenes/*.scene)")->required();
  return {cmd, [input] { return run_scene(*input); }};
}

}  // namespace qg::cli
