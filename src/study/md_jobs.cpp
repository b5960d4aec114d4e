// The MD jobs gas, compress and prepare (md_jobs.hpp), their progress events and the option
// parsers they share; triax is in md_triax_job.cpp.
#include "quasigran/study/md_jobs.hpp"

#include "quasigran/analysis/packing.hpp"
#include "quasigran/io/state_io.hpp"
#include "quasigran/md/gas.hpp"
#include "quasigran/study/events.hpp"

#include "option_checks.hpp"

#include <algorithm>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <stdexcept>

namespace qg::study {

using nlohmann::json;
namespace fs = std::filesystem;
using detail::require_in;
using detail::require_positive;

// --- tables --------------------------------------------------------------------

Table history_table(const std::vector<md::HistoryRow>& rows) {
  Table t;
  t.columns.reserve(5);  // the references below stay valid
  auto& time = t.add("time", "%.17g").values;
  auto& phi = t.add("solid_fraction", "%.17g").values;
  auto& P = t.add("pressure", "%.17g").values;
  auto& z = t.add("z", "%.17g").values;
  auto& ek = t.add("kinetic_energy", "%.17g").values;
  for (const auto& r : rows) {
    time.push_back(r.time);
    phi.push_back(r.solid_fraction);
    P.push_back(r.pressure);
    z.push_back(r.z);
    ek.push_back(r.kinetic_energy);
  }
  return t;
}

Table triaxial_table(const std::vector<md::TriaxialRow>& rows) {
  static const char* const names[] = {"time",     "eps_a",  "eps_v",           "sigma_1",
                                      "sigma_2",  "sigma_3", "q_over_P",       "z",
                                      "z_star",   "sliding_fraction", "kinetic_energy", "inertia_number"};
  Table t;
  t.columns.reserve(std::size(names) + 1);
  for (const char* name : names) t.add(name, "%.17g").values.reserve(rows.size());
  t.add("branch", "%.0f");
  for (const auto& r : rows) {
    const double v[] = {r.time,   r.eps_a,    r.eps_v, r.sigma1, r.sigma2,           r.sigma3,
                        r.q_over_p, r.z,      r.z_star, r.sliding_fraction, r.kinetic_energy, r.inertia};
    for (std::size_t k = 0; k < std::size(v); ++k) t.columns[k].values.push_back(v[k]);
    t.columns.back().values.push_back(static_cast<double>(r.branch));
  }
  return t;
}

// --- option parsers ----------------------------------------------------------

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

// --- gas -----------------------------------------------------------------------

namespace {

// The grain count of gas and prepare: at least a pair.
void check_grains(std::size_t grains) { require_in<std::size_t>("--grains", grains, 2, 100'000'000); }

void check_gas_options(const GasOptions& o) {
  check_grains(o.grains);
  require_in("--solid-fraction", o.solid_fraction, 1e-6, 0.4);
  if (o.diameter) require_positive("--diameter", *o.diameter);
  if (o.diameter && !o.size_distribution.empty())
    throw Error("--diameter excludes --size-distribution (equal spheres, or a size distribution)");
}

void check_compress_options(const CompressOptions& o) {
  if (o.out.empty()) throw Error("--out is required");
  require_positive("--pressure", o.pressure);
  if (o.mu) detail::require_non_negative("--mu", *o.mu);
  if (o.zeta) require_in("--zeta", *o.zeta, 0.0, 1.0);
  require_positive("--max-steps", o.max_steps);
  require_positive("--control-inertia", o.control_inertia);
  require_positive("--control-gain", o.control_gain);
  require_in("--dt-safety", o.dt_safety, 1e-4, 0.5);
}

void check_prepare_options(const PrepareOptions& o) {
  if (o.out.empty()) throw Error("--out is required");
  if (o.protocol != "A" && o.protocol != "C")
    throw Error("--protocol: unknown protocol '" + o.protocol + "' (known: A, C)");
  check_grains(o.grains);
  for (const double p : o.pressures) require_positive("--pressures", p);
  require_positive("--max-steps", o.max_steps);
}

}  // namespace

JobResult run_gas(const GasOptions& o, const Hooks&) {
  check_gas_options(o);
  const SizeDistribution sizes =
      o.size_distribution.empty() ? SizeDistribution::monodisperse(o.diameter.value_or(md::GasSettings{}.diameter))
                                  : parse_size_option(o.size_distribution);
  JobResult r;
  r.state = md::random_gas(o.grains, o.solid_fraction, o.seed, sizes);
  if (!o.out.empty()) write_state(r.state, o.out);
  return r;
}

// --- compress --------------------------------------------------------------------

CompressJobResult run_compress(State state, const CompressOptions& o, const Hooks& hooks) {
  check_compress_options(o);
  if (o.mu) state.material.mu = *o.mu;
  if (o.zeta) state.material.zeta = *o.zeta;
  md::Settings settings;
  settings.control_inertia = o.control_inertia;
  settings.control_gain = o.control_gain;
  settings.dt_safety = o.dt_safety;
  settings.ncc = o.ncc;
  md::RunSettings run;
  run.max_steps = o.max_steps;
  run.stop_requested = hooks.stop;
  if (hooks.on_progress) run.on_progress = [&](const md::Progress& p) { hooks.on_progress(events::md_progress("compress", p)); };
  CompressJobResult r;
  r.md = md::compress_isotropic(state, o.pressure, settings, run);
  const fs::path path(o.out);
  const std::string stem = (path.parent_path() / path.stem()).string();
  const bool ok = r.md.info.ok();
  r.state_file = ok ? o.out : stem + ".unfinished" + path.extension().string();
  write_state(state, r.state_file);
  r.records = history_table(r.md.history);
  write_csv(r.records, stem + ".history.csv");
  json& summary = r.summary;
  summary = describe(state);
  summary["equilibrium"] = ok;
  summary["stopped_by_signal"] = r.md.info.status == Status::Stopped;
  summary["steps"] = r.md.info.iterations;
  summary["wall_seconds"] = r.md.info.seconds;
  summary["state_file"] = r.state_file;
  const auto& e = r.md.last.equilibrium;
  summary["equilibrium_criteria"] = {{"force", e.force},     {"torque", e.torque},
                                     {"kinetic", e.kinetic}, {"stress", e.stress},
                                     {"force_tol", e.force_tol}, {"kinetic_tol", e.kinetic_tol}};
  write_file_atomic(stem + ".summary.json", [&](std::ostream& os) { os << summary.dump(2) << '\n'; });
  r.exit_status = ok ? 0 : 2;
  r.state = std::move(state);
  return r;
}

// --- prepare ---------------------------------------------------------------------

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

// OUT/summary.json as an earlier run left it (an empty object if none or unreadable).
json read_prepare_summary(const fs::path& path) {
  if (!fs::exists(path)) return json::object();
  std::ifstream in(path);
  json summary = json::parse(in, nullptr, false);
  if (summary.is_discarded() || !summary.is_object()) return json::object();
  return summary;
}

}  // namespace

PrepareJobResult run_prepare(const PrepareOptions& opt, const Hooks& hooks) {
  check_prepare_options(opt);
  md::PrepareSettings o;
  if (!opt.size_distribution.empty()) o.sizes = parse_size_option(opt.size_distribution);
  o.protocol = opt.protocol[0];
  o.grains = opt.grains;
  o.pressures = opt.pressures;
  o.max_steps = opt.max_steps;
  o.out_dir = opt.out;
  o.stop_requested = hooks.stop;
  if (hooks.on_progress) {
    o.on_stage = [&](const md::PrepareStage& s) { hooks.on_progress(events::prepare_stage(s)); };
    o.on_progress = [&](const md::Progress& p) { hooks.on_progress(events::md_progress("prepare", p)); };
  }
  std::error_code ec;
  fs::create_directories(opt.out, ec);
  if (ec || !fs::is_directory(opt.out)) throw Error("--out: cannot create directory '" + opt.out + "'");
  const fs::path summary_path = fs::path(opt.out) / "summary.json";
  PrepareJobResult result;
  json& summary = result.summary;
  summary = read_prepare_summary(summary_path);
  for (const auto seed : parse_seeds(opt.seeds)) {
    o.seed = seed;
    for (auto& r : md::prepare(o)) {
      const std::string name = fs::path(r.file).filename().string();
      summary[name] = prepared_to_json(o.protocol, seed, r);
      if (r.equilibrium)  // the stage is done: forget the entry of its unfinished state
        summary.erase(name.substr(0, name.size() - 6) + ".unfinished.state");
      if (!r.equilibrium) result.exit_status = 2;
      result.prepared.push_back(std::move(r));
    }
    write_file_atomic(summary_path.string(), [&](std::ostream& os) { os << summary.dump(2) << '\n'; });
    if (hooks.stop && *hooks.stop) break;
  }
  if (!result.prepared.empty()) result.state = read_state(result.prepared.back().file);
  return result;
}

}  // namespace qg::study
