// The static solver's jobs (quasigran/study/statics_jobs.hpp): moduli and the static path.
#include "quasigran/study/statics_jobs.hpp"
#include "quasigran/study/events.hpp"

#include "option_checks.hpp"

#include "quasigran/io/path_output.hpp"
#include "quasigran/io/state_io.hpp"
#include "quasigran/statics/network.hpp"

#include <ostream>

namespace qg::study {

namespace {

using detail::bad_value;  // "--name: value must be <what> (got <v>)"
using detail::require_positive;

}  // namespace

ModuliJobResult run_moduli(const State& state, const ModuliOptions& o, const Hooks& /*hooks*/) {
  if (!(o.regularization >= 0 && o.regularization <= 1e-3))
    bad_value("--regularization", "in [0, 0.001]", o.regularization);
  statics::require_equilibrium(state);
  statics::ModuliSettings set;
  set.strains = o.diagonal ? statics::StrainDofs::Diagonal : statics::StrainDofs::Full;
  set.condensation.regularization = o.regularization;
  statics::ModuliSolver solver(set);
  solver.compute(state);
  if (!solver.info().ok())
    throw Error("moduli: the grain stiffness could not be factored or condensed (residual " +
                std::to_string(solver.result().residual) +
                "): the network has a mechanism the regularization does not absorb");
  ModuliJobResult r;
  r.result = solver.result();
  r.summary = statics::to_json(r.result);
  r.exit_status = r.result.mechanism ? 2 : 0;
  return r;
}

namespace {
// The --preconditioner word, as statics::to_string spells each choice.
statics::Preconditioner parse_preconditioner(const std::string& word) {
  for (auto p : {statics::Preconditioner::Auto, statics::Preconditioner::Cholmod, statics::Preconditioner::Amg})
    if (word == statics::to_string(p)) return p;
  throw Error("--preconditioner: must be auto, cholmod or amg (got '" + word + "')");
}
}  // namespace

statics::PathSettings path_settings(const StaticPathOptions& o) {
  if (o.path != "triaxial") throw Error("--path: unknown loading path '" + o.path + "' (triaxial)");
  if (o.control != "stress" && o.control != "strain")
    throw Error("--control: '" + o.control + "' is neither stress nor strain");
  require_positive("--q-max", o.q_max);
  if (o.dq != 0) require_positive("--dq", o.dq);
  if (o.increments < 0) bad_value("--increments", "positive", o.increments);
  require_positive("--deps", o.deps);
  for (double u : o.unload_at) require_positive("--unload-at", u);
  if (!(o.tolerance >= 1e-14 && o.tolerance <= 1e-4)) bad_value("--tolerance", "in [1e-14, 0.0001]", o.tolerance);
  if (o.max_increments <= 0) bad_value("--max-increments", "positive", o.max_increments);
  if (o.relax_steps < 0) bad_value("--relax-steps", "non-negative", static_cast<double>(o.relax_steps));
  if (!(o.relax_inertia >= 0 && o.relax_inertia <= 1e-2)) bad_value("--relax-inertia", "in [0, 0.01]", o.relax_inertia);
  const auto preconditioner = parse_preconditioner(o.preconditioner);
  if (preconditioner == statics::Preconditioner::Amg && !statics::amg_available())
    throw Error("--preconditioner amg: this build has no hypre (install libhypre-dev and rebuild)");
  if (o.law_substeps < 1 || o.law_substeps > 1000) bad_value("--law-substeps", "in [1, 1000]", o.law_substeps);
  if (o.crossing != "md" && o.crossing != "energy")
    throw Error("--crossing: must be md or energy (got '" + o.crossing + "')");
  if (o.dq > 0 && o.increments > 0) throw Error("static: give --dq or --increments, not both");
  statics::PathSettings set;
  set.control = o.control == "strain" ? statics::PathControl::Strain : statics::PathControl::Stress;
  set.q_max = o.q_max;
  if (o.dq > 0)
    set.dq = o.dq;
  else if (o.increments > 0)
    set.dq = o.q_max / o.increments;
  set.deps = o.deps;
  set.unload_at = o.unload_at;
  for (double u : set.unload_at)
    if (u >= set.q_max) throw Error("static: --unload-at values must be below --q-max");
  set.tolerance = o.tolerance;
  set.strain_takeover = !o.stress_only;
  set.max_increments = o.max_increments;
  set.relax_steps = o.relax_steps;
  set.relax_inertia = o.relax_inertia;
  set.preconditioner = preconditioner;
  set.crossing = o.crossing == "energy" ? statics::SnapCrossing::EnergyMinimization : statics::SnapCrossing::MdRelaxation;
  set.stability = o.stability;
  set.law_substeps = o.law_substeps;
  return set;
}

std::string summary_path(const std::string& csv_path) {
  std::string stem = csv_path;
  if (stem.size() > 4 && stem.substr(stem.size() - 4) == ".csv") stem.resize(stem.size() - 4);
  return stem + ".json";
}

StaticPathJobResult run_static_path(const State& state, const StaticPathOptions& o, const Hooks& hooks) {
  StaticPathJobResult out;
  out.settings = path_settings(o);
  statics::PathSettings set = out.settings;
  set.stop_requested = hooks.stop;
  if (hooks.on_progress)
    set.on_progress = [&hooks](const statics::PathProgress& p) { hooks.on_progress(events::path_progress(p)); };
  out.result = statics::StaticPath(set).run(state);
  const statics::PathResult& r = out.result;
  out.summary = qg::to_json(r, out.settings);
  if (r.capacity.checked)
    out.summary["rigid_capacity"] = {{"status", r.capacity.status}, {"q_over_P", r.capacity.q_over_P},
                                     {"upper_bound", r.capacity.upper_bound}, {"verdict", r.capacity.verdict}};
  out.records = path_table(r);
  if (!o.out.empty()) {
    write_csv(out.records, o.out);
    write_file_atomic(summary_path(o.out), [&](std::ostream& f) { f << out.summary.dump(2) << '\n'; });
  }
  if (!o.state_out.empty()) write_state(statics::with_touching_contacts(r.final_state), o.state_out);
  out.exit_status = r.end == statics::PathEnd::ReachedQmax ? 0 : 2;
  return out;
}

}  // namespace qg::study
