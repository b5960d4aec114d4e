// The static path's output (quasigran/io/path_output.hpp): the CSV of its increments and the
// JSON summary.
#include "quasigran/io/path_output.hpp"

#include "quasigran/io/state_io.hpp"

#include <algorithm>
#include <cmath>
#include <ostream>

namespace qg {

study::Table path_table(const statics::PathResult& r) {
  study::Table t;
  // Each column: its name, its CSV format, and the record's value.
  auto col = [&](const char* name, const char* format, auto get) {
    auto& c = t.add(name, format);
    c.values.reserve(r.records.size());
    for (const auto& x : r.records) c.values.push_back(static_cast<double>(get(x)));
  };
  using R = statics::IncrementRecord;
  const char* g10 = "%.10g";
  const char* g4 = "%.4g";
  const char* integer = "%.0f";
  col("eps_a", g10, [](const R& x) { return x.eps_a; });
  col("eps_v", g10, [](const R& x) { return x.eps_v; });
  col("q_over_P", g10, [](const R& x) { return x.q_over_P; });
  col("sigma_1", g10, [](const R& x) { return x.sigma[0]; });
  col("sigma_2", g10, [](const R& x) { return x.sigma[1]; });
  col("sigma_3", g10, [](const R& x) { return x.sigma[2]; });
  col("n_sliding", integer, [](const R& x) { return x.n_sliding; });
  col("n_open", integer, [](const R& x) { return x.n_open; });
  col("iterations", integer, [](const R& x) { return x.iterations; });
  col("halvings", integer, [](const R& x) { return x.halvings; });
  col("residual", g4, [](const R& x) { return x.residual; });
  col("max_force", g4, [](const R& x) { return x.max_force; });
  col("max_torque", g4, [](const R& x) { return x.max_torque; });
  col("stress_error", g4, [](const R& x) { return x.stress_error; });
  col("coulomb_excess", g4, [](const R& x) { return x.coulomb_excess; });
  col("min_slip_work", g4, [](const R& x) { return x.min_slip_work; });
  col("gmres_iterations", integer, [](const R& x) { return x.gmres_iterations; });
  col("factorizations", integer, [](const R& x) { return x.factorizations; });
  col("n_new_contacts", integer, [](const R& x) { return x.n_new_contacts; });
  col("max_new_overlap", g4, [](const R& x) { return x.max_new_overlap; });
  col("relax_md_steps", integer, [](const R& x) { return x.relax_md_steps; });
  col("det_sign", integer, [](const R& x) { return x.det_sign; });
  col("negative_modes", integer, [](const R& x) { return x.negative_modes; });
  col("near_cone", integer, [](const R& x) { return x.near_cone; });
  col("det_sign_near_cone", integer, [](const R& x) { return x.det_sign_near_cone; });
  return t;
}

void write_path_csv(const statics::PathResult& r, const std::string& path) { study::write_csv(path_table(r), path); }

nlohmann::json to_json(const statics::PathResult& r, const statics::PathSettings& s) {
  nlohmann::json j;
  j["end"] = statics::to_string(r.end);
  j["status"] = to_string(r.info.status);
  j["reason"] = r.info.message;
  j["reached_q_max"] = r.end == statics::PathEnd::ReachedQmax;
  j["q_over_P_end"] = r.q_end;
  j["q_over_P_peak"] = r.q_peak;
  j["strain_takeover_at"] = r.takeover_q >= 0 ? nlohmann::json(r.takeover_q) : nlohmann::json(nullptr);
  j["new_contacts_from"] = r.new_contacts_q >= 0 ? nlohmann::json(r.new_contacts_q) : nlohmann::json(nullptr);
  if (s.stability)
    j["unstable_from"] = r.unstable_q >= 0 ? nlohmann::json(r.unstable_q) : nlohmann::json(nullptr);
  j["turning_points"] = nlohmann::json::array();
  for (const statics::TurningPoint& t : r.turns)
    j["turning_points"].push_back({{"record", t.record}, {"q_over_P", t.q_over_P}, {"eps_a", t.eps_a},
                                   {"E_m", std::isfinite(t.E_m) ? nlohmann::json(t.E_m) : nlohmann::json(nullptr)}});
  j["increments"] = r.records.empty() ? 0 : r.records.size() - 1;
  j["pressure"] = r.pressure;
  j["active_grains"] = r.active_grains;
  j["contacts"] = r.contacts;
  j["seconds"] = r.seconds;
  j["cpu_seconds"] = r.cpu_seconds;
  j["factorizations"] = r.factorizations;
  j["preconditioner"] = statics::to_string(r.preconditioner);  // the one used (settings: the one asked)
  j["factor_nonzeros"] = r.factor_nonzeros;
  j["gmres_iterations"] = r.gmres_iterations;
  j["lu_solves"] = r.lu_solves;
  j["continuation_iterations"] = r.continuation_iterations;
  j["renetworks"] = r.renetworks;
  j["grains_left_network"] = r.removed_grains;
  j["relaxations"] = r.relaxations;
  j["accepted_at_spec_tolerance"] = r.accepted_at_spec_tolerance;
  j["relax_md_steps"] = r.relax_md_steps;
  j["relax_seconds"] = r.relax_seconds;
  j["energy_crossings"] = r.energy_crossings;
  j["energy_failures"] = r.energy_failures;
  j["energy_iterations"] = r.energy_iterations;
  j["energy_seconds"] = r.energy_seconds;
  j["factor_seconds"] = r.factor_seconds;
  j["gmres_seconds"] = r.gmres_seconds;
  j["assembly_seconds"] = r.assembly_seconds;
  j["setup_seconds"] = r.setup_seconds;
  j["precondition_seconds"] = r.precondition_seconds;
  j["evaluate_seconds"] = r.evaluate_seconds;
  j["verify_seconds"] = r.verify_seconds;
  j["evaluations"] = r.evaluations;
  j["newton_iterations"] = r.newton_iterations;
  if (!r.records.empty()) {
    const auto& last = r.records.back();
    j["last"] = {{"eps_a", last.eps_a}, {"eps_v", last.eps_v}, {"q_over_P", last.q_over_P},
                 {"n_sliding", last.n_sliding}, {"n_open", last.n_open}, {"residual", last.residual},
                 {"n_new_contacts", last.n_new_contacts}, {"max_new_overlap", last.max_new_overlap}};
    double worst = 0;
    for (const auto& x : r.records) worst = std::max(worst, x.residual);
    j["max_residual"] = worst;
  }
  j["settings"] = {{"control", s.control == statics::PathControl::Stress ? "stress" : "strain"},
                   {"q_max", s.q_max}, {"dq", s.dq}, {"deps", s.deps}, {"unload_at", s.unload_at},
                   {"tolerance", s.tolerance}, {"max_halvings", s.max_halvings}, {"takeover_after_halvings", s.takeover_after_halvings},
                   {"strain_takeover", s.strain_takeover}, {"continuation_budget", s.continuation_iterations},
                   {"relax_steps", s.relax_steps},
                   {"preconditioner", statics::to_string(s.preconditioner)}, {"law_substeps", s.law_substeps},
                   {"crossing", s.crossing == statics::SnapCrossing::EnergyMinimization ? "energy" : "md"}, {"relax_after_halvings", s.relax_after_halvings},
                   {"relax_zeta", s.relax_zeta}, {"relax_inertia", s.relax_inertia}, {"stability", s.stability},
                   {"limit_strain_window", s.limit_strain_window},
                   {"limit_q_tolerance", s.limit_q_tolerance}};
  return j;
}

}  // namespace qg
