// moduli (and static): the static solver on a fixed contact network (SPEC §5).
// GCC 12 with -march=native warns falsely (-Wmaybe-uninitialized, GCC bug 105593) inside its
// AVX-512 headers where Eigen reduces dynamic-size vectors; the pragma must precede the includes.
#pragma GCC diagnostic ignored "-Wmaybe-uninitialized"
#include "commands/command.hpp"
#include "quasigran/io/state_io.hpp"
#include "quasigran/statics/moduli.hpp"

#include <cstdio>
#include <iostream>
#include <memory>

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
            if (solver.info() != Eigen::Success)
              throw Error("moduli: the grain stiffness could not be factored or condensed (residual " +
                          std::to_string(solver.result().residual) + "): the network has a mechanism the regularization does not absorb");
            if (a->as_json)
              std::cout << statics::to_json(solver.result()).dump(2) << '\n';
            else
              print_moduli(solver.result());
            return solver.result().mechanism ? 2 : 0;
          }};
}

}  // namespace qg::cli
