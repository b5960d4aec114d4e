// info, gas and convert: reading, describing, generating (study::run_gas) and converting states.
#include "commands/command.hpp"
#include "commands/md_options.hpp"
#include "quasigran/io/state_io.hpp"
#include "quasigran/study/state_jobs.hpp"

#include <cstdio>
#include <iostream>
#include <memory>

namespace qg::cli {

using nlohmann::json;

void print_info(const State& s, bool as_json) {
  const json j = study::run_info(s).summary;
  if (as_json) {
    std::cout << j.dump(2) << '\n';
    return;
  }
  const auto& st = j["stress"]["total"];
  std::printf("grains           %zu\n", s.grains.size());
  const auto& sz = j["sizes"];
  std::printf("diameters [m]    min %.6g  max %.6g  mean %.6g  (%s)\n", sz["d_min"].get<double>(),
              sz["d_max"].get<double>(), sz["mean"].get<double>(), sz["distribution"].get<std::string>().c_str());
  std::printf("cell             %.6g x %.6g x %.6g\n", s.cell.L[0], s.cell.L[1], s.cell.L[2]);
  std::printf("solid fraction   %.6f\n", j["solid_fraction"].get<double>());
  std::printf("stress [Pa]      %.6g %.6g %.6g | %.6g %.6g %.6g\n", st[0][0].get<double>(),
              st[1][1].get<double>(), st[2][2].get<double>(), st[0][1].get<double>(),
              st[0][2].get<double>(), st[1][2].get<double>());
  std::printf("pressure [Pa]    %.6g  (kinetic part %.3g)\n", j["pressure"].get<double>(),
              (j["stress"]["kinetic"][0][0].get<double>() + j["stress"]["kinetic"][1][1].get<double>() +
               j["stress"]["kinetic"][2][2].get<double>()) / 3);
  if (!j["kappa"].is_null())
    std::printf("kappa            %.6g  (paper's (E/P)^(2/3): %.6g)\n", j["kappa"].get<double>(),
                j["kappa_paper"].get<double>());
  const auto& z = j["coordination"];
  std::printf("z, z*            %.4f  %.4f  (rattlers %.2f%%)\n", z["z"].get<double>(),
              z["z_star"].get<double>(), 100 * z["rattler_fraction"].get<double>());
  if (z["size_classes"].size() > 1)
    for (const auto& k : z["size_classes"]) {
      const double lo = k["d_lo"].get<double>(), hi = k["d_hi"].get<double>();
      char range[64];
      if (lo == hi)
        std::snprintf(range, sizeof range, "%.4g", lo);
      else
        std::snprintf(range, sizeof range, "%.4g-%.4g", lo, hi);
      std::printf("  d %-15s %zu grains, rattlers %.2f%%, z* %.4f\n", range, k["grains"].get<std::size_t>(),
                  100 * k["rattler_fraction"].get<double>(), k["z_star"].get<double>());
    }
  const auto& c = j["contacts"];
  std::printf("contacts         %zu  mean FN %.4g N  max FN %.4g N  at Coulomb limit %.2f%%\n",
              c["count"].get<std::size_t>(), c["mean_fn"].get<double>(), c["max_fn"].get<double>(),
              100 * c["coulomb_fraction"].get<double>());
  if (!j["residuals"].is_null())
    std::printf("residuals        max |F|/(a^2 P) %.3e  max |T|/(a^3 P) %.3e\n",
                j["residuals"]["max_force_over_a2P"].get<double>(),
                j["residuals"]["max_torque_over_a3P"].get<double>());
}

Command add_info_command(CLI::App& app) {
  struct Args {
    std::string input;
    bool as_json = false;
  };
  auto a = std::make_shared<Args>();
  auto* cmd = app.add_subcommand("info", "describe a state (native .state or LAMMPS data)");
  cmd->add_option("STATE", a->input, "state file")->required();
  cmd->add_flag("--json", a->as_json, "print JSON");
  return {cmd, [a] {
            print_info(read_state(a->input), a->as_json);
            return 0;
          }};
}

Command add_gas_command(CLI::App& app) {
  auto a = std::make_shared<study::GasOptions>();
  auto* cmd = app.add_subcommand("gas", "random non-overlapping gas of spheres (equal, or of a size distribution)");
  add_gas_options(cmd, *a);
  cmd->add_option("--out", a->out, "output file (.state, .data, .dump, .vtk)")->required();
  return {cmd, [a] { return study::run_gas(*a).exit_status; }};
}

Command add_convert_command(CLI::App& app) {
  struct Args {
    std::string input, output;
  };
  auto a = std::make_shared<Args>();
  auto* cmd = app.add_subcommand("convert", "convert a state between formats (by extension)");
  cmd->add_option("IN", a->input, "input state (.state or LAMMPS data)")->required();
  cmd->add_option("OUT", a->output, "output (.state, .data, .lmp, .dump, .vtk)")->required();
  return {cmd, [a] {
            write_state(read_state(a->input), a->output);
            return 0;
          }};
}

}  // namespace qg::cli
