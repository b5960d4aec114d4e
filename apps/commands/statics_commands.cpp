// moduli (and static): the static solver on a fixed contact network (SPEC §5).
#include "commands/command.hpp"
#include "commands/progress.hpp"
#include "quasigran/study/events.hpp"
#include "quasigran/io/state_io.hpp"
#include "quasigran/study/statics_jobs.hpp"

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
    bool as_json = false;
    study::ModuliOptions o;
  };
  auto a = std::make_shared<Args>();
  auto* cmd = app.add_subcommand("moduli", "elastic moduli of an equilibrium state (static solver, all contacts sticking)");
  cmd->add_option("STATE", a->input, "equilibrium state")->required();
  cmd->add_flag("--json", a->as_json, "print JSON");
  cmd->add_flag("--diagonal", a->o.diagonal, "normal strains only (no shear DOFs)");
  cmd->add_option("--regularization", a->o.regularization, "diagonal shift of K_gg, relative to its mean diagonal (0 .. 1e-3)");
  return {cmd, [a] {
            const study::ModuliJobResult r = study::run_moduli(read_state(a->input), a->o);
            if (a->as_json)
              std::cout << r.summary.dump(2) << '\n';
            else
              print_moduli(r.result);
            return r.exit_status;
          }};
}

namespace {

// The static path's progress event (study::run_static_path) as the line print_path_progress prints.
void print_static_event(const nlohmann::json& e) {
  if (e.value("stage", "") != "static path") return;
  print_path_progress(study::events::path_progress_of(e));
}

// What `static` prints on stdout once the path ran.
void print_static(const study::StaticPathJobResult& job) {
  const statics::PathResult& r = job.result;
  if (r.capacity.checked)
    std::printf("rigid-grain capacity of the network at q/P = %.6g (Ipopt, %s): q/P = %.6f (dual bound "
                "%.6f): %s\n", statics::limit_end(r.end) ? r.q_peak : r.q_end,
                r.capacity.status.c_str(), r.capacity.q_over_P,
                r.capacity.upper_bound, r.capacity.verdict.c_str());
  std::printf("%s: %s\n", statics::to_string(r.end), r.info.message.c_str());
  if (r.takeover_q >= 0)
    std::printf("stress increments failed at q/P = %.6g; axial-strain increments continued to q/P %.6g "
                "(peak %.6g)\n", r.takeover_q, r.q_end, r.q_peak);
  for (const auto& t : r.turns)
    std::printf("load reversal at q/P %.6g (eps_a %.6g): E_m of the network there %.6g MPa\n", t.q_over_P,
                t.eps_a, 1e-6 * t.E_m);
  if (r.relaxations > 0)
    std::printf("snap-throughs crossed by MD relaxation: %d (%ld MD steps, %.1f s)\n", r.relaxations,
                r.relax_md_steps, r.relax_seconds);
  if (r.accepted_at_spec_tolerance > 0)
    std::printf("relaxed increments accepted at the SPEC's equilibrium tolerance (Newton could not finish them to "
                "--tolerance): %d\n", r.accepted_at_spec_tolerance);
  if (r.new_contacts_q >= 0)
    std::printf("pairs outside the fixed network overlap from q/P %.6g on (new contacts the network ignores, "
                "as MD NCC does): %d at the end, deepest h/R %.3g\n", r.new_contacts_q,
                r.records.back().n_new_contacts, r.records.back().max_new_overlap);
  std::printf("increments %zu, q/P %.6g, eps_a %.6g, eps_v %.6g, sliding %d, open %d, max residual %.3g, %.2f s\n",
              r.records.size() - 1, r.q_end, r.records.back().eps_a, r.records.back().eps_v,
              r.records.back().n_sliding, r.records.back().n_open, job.summary.value("max_residual", 0.0), r.seconds);
}

}  // namespace

Command add_static_command(CLI::App& app) {
  struct Args {
    std::string input;
    study::StaticPathOptions o;
  };
  auto a = std::make_shared<Args>();
  auto& o = a->o;
  auto* cmd = app.add_subcommand("static", "quasistatic path of a fixed contact network (static solver)");
  cmd->add_option("STATE", a->input, "equilibrium state")->required();
  cmd->add_option("--path", o.path, "loading path (triaxial)");
  cmd->add_option("--q-max", o.q_max, "end of the path, deviator q/P (> 0)");
  cmd->add_option("--dq", o.dq, "q/P per increment (stress control)");
  cmd->add_option("--increments", o.increments, "number of increments to q-max (stress control)");
  cmd->add_option("--control", o.control, "stress (sigma_1 raised) or strain (eps_1 raised, passes a peak)");
  cmd->add_option("--deps", o.deps, "axial strain per increment (strain control)");
  cmd->add_option("--unload-at", o.unload_at, "q/P turning points: unload to q = 0 there, then reload (reached by strain increments where stress increments fail)")
      ->delimiter(',');
  cmd->add_flag("--stress-only", o.stress_only,
                "stress control: stop where a stress increment fails instead of continuing with axial-strain "
                "increments to the limit load");
  cmd->add_option("--tolerance", o.tolerance, "Newton tolerance on the scaled residual (1e-14 .. 1e-4)");
  cmd->add_option("--max-increments", o.max_increments, "increment budget");
  cmd->add_option("--relax-steps", o.relax_steps,
                  "MD steps allowed to cross a snap-through (an axial-strain increment with no equilibrium "
                  "nearby) by relaxation of the network at fixed strain; 0: off, the path stops there")
      ->capture_default_str();
  cmd->add_option("--relax-inertia", o.relax_inertia,
                  "inertia number at which a crossing's strain is applied before the relaxation (as MD NCC "
                  "applies it); 0: at once, affinely")
      ->capture_default_str();
  cmd->add_option("--law-substeps", o.law_substeps,
                  "the contact law over each increment in this many equal steps along the straight path of the "
                  "grains (the tangential force integrated as MD integrates it; the increment's error falls "
                  "with it)")
      ->capture_default_str();
  cmd->add_option("--preconditioner", o.preconditioner,
                  "GMRES's preconditioner: cholmod (a factor of the tangent's symmetric part), amg (hypre "
                  "BoomerAMG; faster on large well-coordinated networks, slower on weak ones) or auto (the "
                  "factor unless CHOLMOD predicts more than 1e6 entries in it, about 700 grains; then amg)")
      ->capture_default_str();
  cmd->add_option("--crossing", o.crossing,
                  "how a snap-through is crossed: md (relaxation of the network) or energy (Ipopt's minimizer "
                  "of its incremental energy); either is finished by Newton")
      ->capture_default_str();
  cmd->add_flag("--stability", o.stability,
                "test each accepted equilibrium's consistent tangent K, axial strain held: the sign of det K "
                "(-1: unstable) and the negative eigenvalues of its symmetric part, also with the contacts "
                "near their Coulomb cone sliding (CSV det_sign, negative_modes, near_cone, det_sign_near_cone; "
                "JSON unstable_from)");
  cmd->add_option("--out", o.out, "CSV of the path (a .json summary is written beside it)");
  cmd->add_option("--state-out", o.state_out, "write the state of the last accepted increment here");
  return {cmd, [a] {
            study::path_settings(a->o);  // bad options are refused before the state is read
            study::Hooks hooks;
            hooks.stop = &g_stop;
            hooks.on_progress = print_static_event;
            const study::StaticPathJobResult r = study::run_static_path(read_state(a->input), a->o, hooks);
            print_static(r);
            return r.exit_status;
          }};
}

}  // namespace qg::cli
