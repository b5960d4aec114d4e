// triax STATE: the MD triaxial test (SPEC §3), CSV time series and a JSON summary.
#include "commands/command.hpp"
#include "quasigran/analysis/packing.hpp"
#include "quasigran/io/state_io.hpp"
#include "quasigran/md/triaxial.hpp"

#include <cstdio>
#include <filesystem>
#include <memory>

namespace qg::cli {

namespace fs = std::filesystem;

namespace {

struct TriaxArgs {
  std::string input, out = "triax.csv", state_out;
  md::TriaxialOptions test;
  double zeta = -1, mu = -1;
  bool ncc = false;
};

int run_triax(const TriaxArgs& a) {
  State state = read_state(a.input);
  // Fail before the run, not after it, when the results cannot be written.
  const fs::path parent = fs::path(a.out).parent_path();
  std::error_code ec;
  if (!parent.empty()) fs::create_directories(parent, ec);
  if (ec || (!parent.empty() && !fs::is_directory(parent)))
    throw Error("--out: cannot create directory '" + parent.string() + "'");
  if (a.mu >= 0) state.material.mu = a.mu;
  if (a.zeta >= 0) state.material.zeta = a.zeta;
  const double P = a.test.pressure > 0 ? a.test.pressure : contact_stress(state).trace() / 3;
  if (P > 0) {
    const Residuals res = residuals(state, P);
    if (res.max_force > 1e-3)
      std::fprintf(stderr, "triax: warning: the initial state is not in equilibrium (max |F|/(a^2 P) = %.2e)\n",
                   res.max_force);
  }
  md::Settings settings;
  settings.ncc = a.ncc;
  md::TriaxialOptions test = a.test;
  test.stop_requested = &g_stop;
  const md::TriaxialResult r = md::run_triaxial(state, test, settings);

  const fs::path path(a.out);
  const std::string stem = (path.parent_path() / path.stem()).string();
  md::write_triaxial_csv(r.rows, a.out);
  nlohmann::json summary = r.summary();
  summary["input"] = a.input;
  summary["inertia_number"] = a.test.inertia;
  summary["ncc"] = a.ncc;
  summary["zeta"] = state.material.zeta;
  summary["mu"] = state.material.mu;
  summary["grains"] = state.grains.size();
  summary["csv"] = a.out;
  write_file_atomic(stem + ".summary.json", [&](std::ostream& o) { o << summary.dump(2) << '\n'; });
  if (!a.state_out.empty()) write_state(state, a.state_out);
  std::fprintf(stderr, "triax: %s after %ld steps (%.1f s); peak q/P %.4f at eps_a %.4g; wrote %s\n",
               r.end_reason.c_str(), r.steps, r.wall_seconds, summary["peak_q_over_P"].get<double>(),
               summary["eps_a_at_peak"].get<double>(), a.out.c_str());
  return r.end_reason == "strain_max" || r.end_reason == "q_back_to_zero" ? 0 : 2;
}

}  // namespace

Command add_triax_command(CLI::App& app) {
  auto a = std::make_shared<TriaxArgs>();
  auto* cmd = app.add_subcommand("triax", "MD triaxial compression: constant axial strain rate, lateral stresses held");
  cmd->add_option("STATE", a->input, "initial (equilibrium) state")->required();
  cmd->add_option("--inertia", a->test.inertia, "inertia number of the axial strain rate")
      ->check(CLI::Range(1e-7, 1.0));
  cmd->add_option("--strain-max", a->test.strain_max, "axial strain where the test ends")
      ->check(CLI::Range(1e-9, 0.5));
  cmd->add_option("--reverse-at", a->test.reverse_at, "axial strains of load reversals (alternating)")
      ->delimiter(',');
  cmd->add_option("--pressure", a->test.pressure, "lateral stress [Pa] (default: the state's pressure)")
      ->check(CLI::PositiveNumber);
  cmd->add_option("--zeta", a->zeta, "normal damping, fraction of critical (default: the state's)")
      ->check(CLI::Range(0.0, 1.0));
  cmd->add_option("--mu", a->mu, "friction coefficient (default: the state's)")->check(CLI::NonNegativeNumber);
  cmd->add_flag("--ncc", a->ncc, "no contact creation: only the initial contacts interact");
  cmd->add_option("--record-strain", a->test.record_strain, "axial strain between CSV rows")
      ->check(CLI::PositiveNumber);
  cmd->add_option("--control-bandwidth", a->test.control_bandwidth, "lateral stress control bandwidth")
      ->check(CLI::Range(1e-3, 10.0));
  cmd->add_option("--max-steps", a->test.max_steps, "step budget")->check(CLI::PositiveNumber);
  cmd->add_option("--out", a->out, "CSV output (the summary goes to OUT's stem + .summary.json)");
  cmd->add_option("--state-out", a->state_out, "write the final state here");
  return {cmd, [a] { return run_triax(*a); }};
}

}  // namespace qg::cli
