// moduli (and static): the static solver on a fixed contact network (SPEC §5).
#include "commands/command.hpp"
#include "commands/progress.hpp"
#include "quasigran/io/path_output.hpp"
#include "quasigran/io/state_io.hpp"
#include "quasigran/statics/incremental.hpp"
#include "quasigran/statics/moduli.hpp"

#include <cstdio>
#include <iostream>
#include <memory>
#include <ostream>
#include <vector>

namespace qg::cli {

namespace {

void print_moduli(const statics::ModuliResult& r) {
  std::printf("network          %d active grains, %zu rattlers, %d contacts, %d grains with 2 contacts\n",
              r.active_grains, r.rattlers, r.contacts, r.two_contact_grains);
  std::printf("pressure [Pa]    %.6g\n", r.pressure);
  const char* names[6] = {"11", "22", "33", "23", "13", "12"};
  std::printf("stiffness tensor C [MPa] (Voigt, engineering shear), exact | affine (Voigt)\n");
  for (Eigen::Index a = 0; a < r.C.rows(); ++a) {
    std::printf("  %s ", names[a]);
    for (Eigen::Index b = 0; b < r.C.cols(); ++b) std::printf(" %9.3f", r.C(a, b) / 1e6);
    std::printf("  |");
    for (Eigen::Index b = 0; b < r.C.cols(); ++b) std::printf(" %9.3f", r.C_voigt(a, b) / 1e6);
    std::printf("\n");
  }
  const auto& e = r.exact;
  const auto& v = r.voigt;
  if (e.defined && v.defined) {
    std::printf("                 exact        affine (Voigt)\n");
    std::printf("E_m [MPa]        %-12.5g %.5g   (axis 1, lateral stresses fixed)\n", e.E_m / 1e6, v.E_m / 1e6);
    std::printf("E_1,2,3 [MPa]    %.5g %.5g %.5g   | %.5g %.5g %.5g\n", e.young[0] / 1e6, e.young[1] / 1e6,
                e.young[2] / 1e6, v.young[0] / 1e6, v.young[1] / 1e6, v.young[2] / 1e6);
    std::printf("nu_m             %-12.5g %.5g\n", e.nu_m, v.nu_m);
    std::printf("bulk B [MPa]     %-12.5g %.5g\n", e.bulk / 1e6, v.bulk / 1e6);
    std::printf("shear G [MPa]    %-12.5g %.5g   (mean C44, C55, C66)\n", e.shear / 1e6, v.shear / 1e6);
  } else {
    std::printf("engineering moduli undefined: the normal-strain block of C is singular\n");
  }
  if (r.mechanism) std::printf("MECHANISM        %s\n", r.mechanism_detail.c_str());
  std::printf("checks           condensation residual %.2e, min eig/max eig %.3e, |K_geo|/|K| %.2e\n",
              r.residual, r.min_eigen_ratio, r.geometric_ratio);
  std::printf("time [s]         assembly %.3f, factorization + condensation %.3f\n", r.seconds_assembly,
              r.seconds_factor);
}

}  // namespace

Command add_moduli_command(CLI::App& app) {
  struct Args {
    std::string input;
    bool as_json = false, diagonal = false;
    double regularization = 1e-10;
  };
  auto a = std::make_shared<Args>();
  auto* cmd = app.add_subcommand("moduli", "elastic moduli of an equilibrium state (static solver, all contacts sticking)");
  cmd->add_option("STATE", a->input, "equilibrium state")->required();
  cmd->add_flag("--json", a->as_json, "print JSON");
  cmd->add_flag("--diagonal", a->diagonal, "normal strains only (no shear DOFs)");
  cmd->add_option("--regularization", a->regularization, "diagonal shift of K_gg, relative to its mean diagonal")
      ->check(CLI::Range(0.0, 1e-3));
  return {cmd, [a] {
            const State s = read_state(a->input);
            statics::require_equilibrium(s);
            statics::ModuliSettings set;
            set.strains = a->diagonal ? statics::StrainDofs::Diagonal : statics::StrainDofs::Full;
            set.condensation.regularization = a->regularization;
            statics::ModuliSolver solver(set);
            solver.compute(s);
            if (!solver.info().ok())
              throw Error("moduli: the grain stiffness could not be factored or condensed (residual " +
                          std::to_string(solver.result().residual) + "): the network has a mechanism the regularization does not absorb");
            if (a->as_json)
              std::cout << statics::to_json(solver.result()).dump(2) << '\n';
            else
              print_moduli(solver.result());
            return solver.result().mechanism ? 2 : 0;
          }};
}

Command add_static_command(CLI::App& app) {
  struct Args {
    std::string input, output, state_out, path = "triaxial", control = "stress";
    double q_max = 1.0, dq = 0, deps = 1e-5;
    int increments = 0;
    std::vector<double> unload_at;
    double tolerance = 1e-9;
    bool stress_only = false;
    int max_increments = 100000;
    long relax_steps = statics::PathSettings{}.relax_steps;
  };
  auto a = std::make_shared<Args>();
  auto* cmd = app.add_subcommand("static", "quasistatic path of a fixed contact network (static solver)");
  cmd->add_option("STATE", a->input, "equilibrium state")->required();
  cmd->add_option("--path", a->path, "loading path (triaxial)")->check(CLI::IsMember({"triaxial"}));
  cmd->add_option("--q-max", a->q_max, "end of the path, deviator q/P")->check(CLI::PositiveNumber);
  cmd->add_option("--dq", a->dq, "q/P per increment (stress control)")->check(CLI::PositiveNumber);
  cmd->add_option("--increments", a->increments, "number of increments to q-max (stress control)")
      ->check(CLI::PositiveNumber);
  cmd->add_option("--control", a->control, "stress (sigma_1 raised) or strain (eps_1 raised, passes a peak)")
      ->check(CLI::IsMember({"stress", "strain"}));
  cmd->add_option("--deps", a->deps, "axial strain per increment (strain control)")->check(CLI::PositiveNumber);
  cmd->add_option("--unload-at", a->unload_at, "q/P turning points: unload to q = 0 there, then reload (reached by strain increments where stress increments fail)")
      ->delimiter(',')->check(CLI::PositiveNumber);
  cmd->add_flag("--stress-only", a->stress_only,
                "stress control: stop where a stress increment fails instead of continuing with axial-strain "
                "increments to the limit load");
  cmd->add_option("--tolerance", a->tolerance, "Newton tolerance on the scaled residual")->check(CLI::Range(1e-14, 1e-4));
  cmd->add_option("--max-increments", a->max_increments, "increment budget")->check(CLI::PositiveNumber);
  cmd->add_option("--relax-steps", a->relax_steps,
                  "MD steps allowed to cross a snap-through (an axial-strain increment with no equilibrium "
                  "nearby) by relaxation of the network at fixed strain; 0: off, the path stops there")
      ->check(CLI::NonNegativeNumber)
      ->capture_default_str();
  cmd->add_option("--out", a->output, "CSV of the path (a .json summary is written beside it)");
  cmd->add_option("--state-out", a->state_out, "write the state of the last accepted increment here");
  return {cmd, [a] {
            if (a->dq > 0 && a->increments > 0) throw Error("static: give --dq or --increments, not both");
            const State s = read_state(a->input);
            statics::PathSettings set;
            set.control = a->control == "strain" ? statics::PathControl::Strain : statics::PathControl::Stress;
            set.q_max = a->q_max;
            set.dq = a->dq > 0 ? a->dq : (a->increments > 0 ? a->q_max / a->increments : 0.01);
            set.deps = a->deps;
            set.unload_at = a->unload_at;
            for (double u : set.unload_at)
              if (u >= set.q_max) throw Error("static: --unload-at values must be below --q-max");
            set.tolerance = a->tolerance;
            set.strain_takeover = !a->stress_only;
            set.max_increments = a->max_increments;
            set.relax_steps = a->relax_steps;
            set.stop_requested = &g_stop;
            set.on_progress = print_path_progress;
            const statics::PathResult r = statics::StaticPath(set).run(s);
            nlohmann::json j = qg::to_json(r, set);
            if (r.capacity.checked) {
              j["rigid_capacity"] = {{"status", r.capacity.status}, {"q_over_P", r.capacity.q_over_P},
                                     {"upper_bound", r.capacity.upper_bound}, {"verdict", r.capacity.verdict}};
              std::printf("rigid-grain capacity of the network at q/P = %.6g (Ipopt, %s): q/P = %.6f (dual bound "
                          "%.6f): %s\n", r.end == statics::PathEnd::LimitLoad ? r.q_peak : r.q_end,
                          r.capacity.status.c_str(), r.capacity.q_over_P,
                          r.capacity.upper_bound, r.capacity.verdict.c_str());
            }
            if (!a->output.empty()) {
              write_path_csv(r, a->output);
              std::string stem = a->output;
              if (stem.size() > 4 && stem.substr(stem.size() - 4) == ".csv") stem.resize(stem.size() - 4);
              write_file_atomic(stem + ".json", [&](std::ostream& o) { o << j.dump(2) << '\n'; });
            }
            if (!a->state_out.empty()) write_state(statics::with_touching_contacts(r.final_state), a->state_out);
            std::printf("%s: %s\n", statics::to_string(r.end), r.reason.c_str());
            if (r.takeover_q >= 0)
              std::printf("stress increments failed at q/P = %.6g; axial-strain increments continued to q/P %.6g "
                          "(peak %.6g)\n", r.takeover_q, r.q_end, r.q_peak);
            for (const auto& t : r.turns)
              std::printf("load reversal at q/P %.6g (eps_a %.6g): E_m of the network there %.6g MPa\n", t.q_over_P,
                          t.eps_a, 1e-6 * t.E_m);
            if (r.relaxations > 0)
              std::printf("snap-throughs crossed by MD relaxation: %d (%ld MD steps, %.1f s)\n", r.relaxations,
                          r.relax_md_steps, r.relax_seconds);
            if (r.new_contacts_q >= 0)
              std::printf("pairs outside the fixed network overlap from q/P %.6g on (new contacts the network ignores, "
                          "as MD NCC does): %d at the end, deepest h/R %.3g\n", r.new_contacts_q,
                          r.records.back().n_new_contacts, r.records.back().max_new_overlap);
            std::printf("increments %zu, q/P %.6g, eps_a %.6g, eps_v %.6g, sliding %d, open %d, max residual %.3g, %.2f s\n",
                        r.records.size() - 1, r.q_end, r.records.back().eps_a, r.records.back().eps_v,
                        r.records.back().n_sliding, r.records.back().n_open, j.value("max_residual", 0.0), r.seconds);
            return r.end == statics::PathEnd::ReachedQmax ? 0 : 2;
          }};
}

}  // namespace qg::cli
