// The static path's output (quasigran/io/path_output.hpp): the CSV of its increments and the
// JSON summary.
#include "quasigran/io/path_output.hpp"

#include "quasigran/io/state_io.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <ostream>

namespace qg {

void write_path_csv(const statics::PathResult& r, const std::string& path) {
  write_file_atomic(path, [&](std::ostream& o) {
    o << "eps_a,eps_v,q_over_P,sigma_1,sigma_2,sigma_3,n_sliding,n_open,iterations,halvings,residual,"
         "max_force,max_torque,stress_error,coulomb_excess,min_slip_work,gmres_iterations,factorizations,"
         "n_new_contacts,max_new_overlap,relax_md_steps\n";
    char buf[512];
    for (const auto& x : r.records) {
      std::snprintf(buf, sizeof buf,
                    "%.10g,%.10g,%.10g,%.10g,%.10g,%.10g,%d,%d,%d,%d,%.4g,%.4g,%.4g,%.4g,%.4g,%.4g,%d,%d,%d,%.4g,%ld\n",
                    x.eps_a, x.eps_v, x.q_over_P, x.sigma[0], x.sigma[1], x.sigma[2], x.n_sliding, x.n_open,
                    x.iterations, x.halvings, x.residual, x.max_force, x.max_torque, x.stress_error,
                    x.coulomb_excess, x.min_slip_work, x.gmres_iterations, x.factorizations, x.n_new_contacts,
                    x.max_new_overlap, x.relax_md_steps);
      o << buf;
    }
  });
}

nlohmann::json to_json(const statics::PathResult& r, const statics::PathSettings& s) {
  nlohmann::json j;
  j["end"] = statics::to_string(r.end);
  j["status"] = to_string(r.info.status);
  j["reason"] = r.reason;
  j["reached_q_max"] = r.end == statics::PathEnd::ReachedQmax;
  j["q_over_P_end"] = r.q_end;
  j["q_over_P_peak"] = r.q_peak;
  j["strain_takeover_at"] = r.takeover_q >= 0 ? nlohmann::json(r.takeover_q) : nlohmann::json(nullptr);
  j["new_contacts_from"] = r.new_contacts_q >= 0 ? nlohmann::json(r.new_contacts_q) : nlohmann::json(nullptr);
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
  j["gmres_iterations"] = r.gmres_iterations;
  j["lu_solves"] = r.lu_solves;
  j["continuation_iterations"] = r.continuation_iterations;
  j["renetworks"] = r.renetworks;
  j["grains_left_network"] = r.removed_grains;
  j["relaxations"] = r.relaxations;
  j["relax_md_steps"] = r.relax_md_steps;
  j["relax_seconds"] = r.relax_seconds;
  j["factor_seconds"] = r.factor_seconds;
  j["gmres_seconds"] = r.gmres_seconds;
  j["assembly_seconds"] = r.assembly_seconds;
  j["setup_seconds"] = r.setup_seconds;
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
                   {"tolerance", s.tolerance}, {"max_halvings", s.max_halvings},
                   {"strain_takeover", s.strain_takeover}, {"continuation_budget", s.continuation_iterations},
                   {"relax_steps", s.relax_steps}, {"relax_after_halvings", s.relax_after_halvings},
                   {"relax_zeta", s.relax_zeta}, {"limit_strain_window", s.limit_strain_window},
                   {"limit_q_tolerance", s.limit_q_tolerance}};
  return j;
}

}  // namespace qg
