// The scene job `static_vs_md` (study/static_vs_md.hpp).
#include "quasigran/study/static_vs_md.hpp"

#include "quasigran/core/types.hpp"
#include "quasigran/io/path_output.hpp"
#include "quasigran/io/state_io.hpp"
#include "quasigran/statics/moduli.hpp"
#include "quasigran/study/events.hpp"

#include <cmath>
#include <filesystem>

namespace qg::study {

namespace fs = std::filesystem;
using nlohmann::json;

double md_q_at(const std::vector<md::TriaxialRow>& rows, double e) {
  for (std::size_t k = 1; k < rows.size() && rows[k].branch == 0; ++k)
    if (rows[k - 1].eps_a <= e && e <= rows[k].eps_a && rows[k].eps_a > rows[k - 1].eps_a) {
      const double t = (e - rows[k - 1].eps_a) / (rows[k].eps_a - rows[k - 1].eps_a);
      return rows[k - 1].q_over_p + t * (rows[k].q_over_p - rows[k - 1].q_over_p);
    }
  return std::nan("");
}

double md_initial_slope(const md::TriaxialResult& md) {
  const json slope = md.summary()["initial_tangent_modulus"];
  return slope.is_number() ? slope.get<double>() : std::nan("");
}

Agreement compare_static_md(double E_m, double md_slope, const std::vector<statics::IncrementRecord>& path,
                            const std::vector<md::TriaxialRow>& md_rows) {
  Agreement a;
  a.E_m = E_m;
  a.md_slope = md_slope;
  a.ratio = E_m / md_slope;
  for (const auto& rec : path) {
    const double q_md = md_q_at(md_rows, rec.eps_a);
    if (std::isfinite(q_md) && std::abs(q_md - rec.q_over_P) > a.max_abs_q_difference)
      a.max_abs_q_difference = std::abs(q_md - rec.q_over_P), a.at_q_over_P = rec.q_over_P;
  }
  return a;
}

namespace {

// E_m of the state's network (ModuliSolver on the normal strains).
double static_E_m(const State& initial, const std::string& state_file) {
  statics::ModuliSettings ms;
  ms.strains = statics::StrainDofs::Diagonal;
  statics::ModuliSolver moduli(ms);
  moduli.compute(initial);
  if (!moduli.info().ok()) throw Error("moduli: the condensation failed on " + state_file);
  return moduli.result().exact.E_m;
}

json report_of(const StaticVsMdSettings& s, const StaticVsMdResult& r) {
  const auto& last = r.path.records.back();
  const json md_summary = r.md.summary();
  const Agreement& a = r.agreement;
  return {{"state", s.state},
          {"static", {{"end", statics::to_string(r.path.end)}, {"reason", r.path.info.message}, {"q_over_P_end", r.path.q_end},
                      {"eps_a_end", last.eps_a}, {"eps_v_end", last.eps_v},
                      {"increments", r.path.records.size() - 1}, {"seconds", r.path.seconds}}},
          {"md_ncc", {{"inertia", r.md_inertia}, {"steps", r.md.info.iterations}, {"seconds", r.md.info.seconds},
                      {"initial_tangent_modulus", md_summary["initial_tangent_modulus"]}}},
          {"E_m_static", a.E_m},
          {"E_m_over_md_initial_slope", a.ratio},
          {"max_abs_q_over_P_difference", a.max_abs_q_difference},
          {"at_q_over_P", a.at_q_over_P}};
}

}  // namespace

StaticVsMdResult run_static_vs_md(const StaticVsMdSettings& s, const Hooks& hooks) {
  const fs::path out = s.out;
  fs::create_directories(out);
  const State initial = read_state(s.state);
  const double E_m = static_E_m(initial, s.state);

  statics::PathSettings ps;
  ps.q_max = s.q_max;
  ps.dq = s.dq;
  ps.stop_requested = hooks.stop;
  if (hooks.on_progress)
    ps.on_progress = [&](const statics::PathProgress& p) { hooks.on_progress(events::path_progress(p)); };
  events::emit(hooks, {{"stage", "static_vs_md"}, {"kind", "static"}, {"state", s.state},
                             {"q_max", ps.q_max}, {"dq", ps.dq}});
  StaticVsMdResult r;
  r.out = s.out;
  r.path = statics::StaticPath(ps).run(initial);
  write_path_csv(r.path, (out / "static.csv").string());

  State md_state = initial;
  md_state.material.zeta = s.zeta;
  md::Settings settings;
  settings.ncc = true;
  md::TriaxialSettings test;
  test.inertia = s.inertia;
  test.strain_max = 1.05 * r.path.records.back().eps_a;
  events::forward_triaxial(test, hooks);
  r.md_inertia = test.inertia;
  r.md_strain_max = test.strain_max;
  events::emit(hooks, {{"stage", "static_vs_md"}, {"kind", "md"}, {"inertia", test.inertia},
                             {"strain_max", test.strain_max}});
  r.md = md::run_triaxial(md_state, test, settings);
  md::write_triaxial_csv(r.md.rows, (out / "md_ncc.csv").string());

  r.agreement = compare_static_md(E_m, md_initial_slope(r.md), r.path.records, r.md.rows);
  r.report = report_of(s, r);
  write_file_atomic((out / "static_vs_md.json").string(), [&](std::ostream& o) { o << r.report.dump(2) << '\n'; });
  return r;
}

}  // namespace qg::study
