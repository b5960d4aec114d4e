// The scene job `triax` (study/triax_study.hpp).
#include "quasigran/study/triax_study.hpp"

#include "quasigran/analysis/packing.hpp"
#include "quasigran/core/types.hpp"
#include "quasigran/io/state_io.hpp"
#include "quasigran/study/events.hpp"

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>

namespace qg::study {

namespace fs = std::filesystem;
using nlohmann::json;

std::string TriaxRun::name() const {
  char buf[160];
  if (source.empty())
    std::snprintf(buf, sizeof buf, "%c-%llu-%g-I%g-zeta%g%s", protocol, static_cast<unsigned long long>(seed),
                  pressure, inertia, zeta, ncc ? "-ncc" : "");
  else
    std::snprintf(buf, sizeof buf, "%s-I%g-zeta%g%s", source.c_str(), inertia, zeta, ncc ? "-ncc" : "");
  return buf;
}

std::vector<TriaxRun> study_runs(const TriaxStudySettings& s) {
  const std::string source = s.state.empty() ? "" : fs::path(s.state).stem().string();
  const auto protocols = source.empty() ? s.protocols : std::vector<char>{'A'};
  const auto seeds = source.empty() ? s.seeds : std::vector<std::uint64_t>{0};
  const auto pressures = source.empty() ? s.pressures : std::vector<double>{0.0};
  std::vector<TriaxRun> runs;
  for (const char p : protocols) {
    if (p != 'A' && p != 'C') throw Error(std::string("unknown protocol '") + p + "' (known: A, C)");
    for (const auto seed : seeds)
      for (const double P : pressures)
        for (const double I : s.inertia)
          for (const double zeta : s.zeta)
            for (const bool ncc : s.ncc) runs.push_back({p, seed, P, I, zeta, ncc, source});
  }
  return runs;
}

std::vector<double> ladder_to(const std::vector<double>& ladder, double pressure) {
  std::vector<double> out;
  for (const double p : ladder)
    if (p <= pressure * (1 + 1e-12)) out.push_back(p);
  if (out.empty() || std::abs(out.back() / pressure - 1) > 1e-9)
    throw Error("pressure " + std::to_string(pressure) + " is not on the preparation ladder");
  return out;
}

namespace {

// The state a run starts from: the settings' `state`, or the prepared state of the protocol,
// seed and pressure (its ladder is prepared when missing).
std::string ensure_state(const TriaxStudySettings& s, const TriaxRun& run, const Hooks& hooks) {
  if (!s.state.empty()) return s.state;
  const fs::path dir = s.states;
  const fs::path file = dir / md::state_file_name(run.protocol, run.seed, run.pressure);
  if (fs::exists(file)) return file.string();
  md::PrepareSettings o;
  o.protocol = run.protocol;
  o.seed = run.seed;
  o.grains = s.grains;
  o.sizes = s.sizes;
  o.out_dir = dir.string();
  o.stop_requested = hooks.stop;
  if (hooks.on_progress) {
    o.on_stage = [&](const md::PrepareStage& st) { hooks.on_progress(events::prepare_stage(st)); };
    o.on_progress = [&](const md::Progress& p) { hooks.on_progress(events::md_progress("prepare", p)); };
  }
  o.max_steps = s.prepare_max_steps;
  try {
    o.pressures = ladder_to(s.ladder, run.pressure);
  } catch (const Error& e) {
    throw Error(s.scene.empty() ? std::string(e.what()) : s.scene + ": " + e.what());
  }
  fs::create_directories(dir);
  events::emit(hooks, {{"stage", "study"}, {"kind", "preparing"}, {"file", file.string()},
                             {"protocol", std::string(1, run.protocol)}, {"seed", run.seed}, {"grains", o.grains}});
  const auto prepared = md::prepare(o);
  if (prepared.empty() || !prepared.back().equilibrium || !fs::exists(file))
    throw Error("study: preparation of " + file.string() + " did not reach equilibrium (rerun to resume)");
  return file.string();
}

// One run's summary: the test's, with the state it started from and that state's figures.
json run_summary(const md::TriaxialResult& r, const std::string& state_file, std::size_t grains) {
  json summary = r.summary();
  summary["state"] = state_file;
  summary["grains"] = grains;
  const json stats = describe(read_state(state_file));
  summary["initial"] = {{"solid_fraction", stats["solid_fraction"]}, {"z_star", stats["coordination"]["z_star"]},
                        {"kappa", stats["kappa"]}};
  return summary;
}

}  // namespace

TriaxStudyResult run_triax_study(const TriaxStudySettings& s, const Hooks& hooks) {
  const std::vector<TriaxRun> runs = study_runs(s);
  const fs::path out = s.out;
  fs::create_directories(out / "runs");
  md::TriaxialSettings test;
  test.strain_max = s.strain_max;
  test.reverse_at = s.reverse_at;
  test.control_bandwidth = s.control_bandwidth;
  events::forward_triaxial(test, hooks);
  TriaxStudyResult result;
  result.runs = runs.size();
  json index = json::array();
  std::size_t k = 0;
  for (const auto& run : runs) {
    if (events::stop_raised(hooks)) break;
    const std::string name = run.name();
    const fs::path csv = out / "runs" / (name + ".csv"), summary_path = out / "runs" / (name + ".summary.json");
    json summary;
    if (fs::exists(csv) && fs::exists(summary_path)) {
      std::ifstream in(summary_path);
      summary = json::parse(in);
      events::emit(hooks, {{"stage", "study"}, {"kind", "kept"}, {"run", ++k}, {"runs", runs.size()}, {"name", name}});
    } else {
      const std::string state_file = ensure_state(s, run, hooks);
      State state = read_state(state_file);
      state.material.mu = s.mu;
      state.material.zeta = run.zeta;
      events::emit(hooks, {{"stage", "study"}, {"kind", "run"}, {"run", ++k}, {"runs", runs.size()},
                                 {"name", name}, {"state", state_file}});
      md::Settings settings;
      settings.ncc = run.ncc;
      test.inertia = run.inertia;
      test.pressure = 0;
      const md::TriaxialResult r = md::run_triaxial(state, test, settings);
      if (r.end == md::TriaxialEnd::Stopped) break;
      summary = run_summary(r, state_file, state.grains.size());
      md::write_triaxial_csv(r.rows, csv.string());
      write_file_atomic(summary_path.string(), [&](std::ostream& o) { o << summary.dump(2) << '\n'; });
    }
    index.push_back({{"name", name}, {"protocol", std::string(1, run.protocol)}, {"seed", run.seed},
                     {"pressure", run.pressure}, {"inertia", run.inertia}, {"zeta", run.zeta},
                     {"ncc", run.ncc}, {"csv", fs::relative(csv, out).string()}, {"summary", summary}});
  }
  result.done = index.size();
  result.index = {{"title", s.title.empty() ? out.filename().string() : s.title}, {"scene", s.scene},
                  {"plot_rescaled", s.plot_rescaled}, {"plot_strain_max", s.plot_strain_max.value_or(s.strain_max)},
                  {"runs", index}};
  result.index_path = (out / "index.json").string();
  write_file_atomic(result.index_path, [&](std::ostream& o) { o << result.index.dump(2) << '\n'; });
  result.stopped = events::stop_raised(hooks);
  return result;
}

}  // namespace qg::study
