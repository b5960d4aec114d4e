// triax STATE: the MD triaxial test (SPEC §3), CSV time series and a JSON summary (the job:
// study::run_triax in study/md_jobs.hpp).
#include "commands/command.hpp"
#include "commands/md_options.hpp"
#include "quasigran/study/events.hpp"
#include "quasigran/io/state_io.hpp"

#include <cstdio>
#include <memory>

namespace qg::cli {

using nlohmann::json;

namespace {

// The stderr lines of the triax events (md_jobs.hpp).
void print_triax_event(const json& e) {
  const std::string kind = e.value("kind", "");
  const double max_force = e.value("max_force", 0.0);
  if (kind == "warning") {
    std::fprintf(stderr, "triax: warning: the initial state is not in equilibrium (max |F|/(a^2 P) = %.2e)\n",
                 max_force);
  } else if (kind == "start") {
    std::fprintf(stderr, "%s\n", md::format_triaxial_start(study::events::triaxial_start_of(e)).c_str());
  } else if (kind == "progress") {
    std::fprintf(stderr, "%s\n", md::format_triaxial_progress(study::events::triaxial_progress_of(e)).c_str());
  } else if (kind == "snapshot") {
    std::string base = e["file"].get<std::string>();
    base.resize(base.size() - 6);  // without ".state"
    const double q = e["q_over_P"].get<double>();
    if (e.contains("relaxed")) {
      const auto& r = e["relaxed"];
      std::fprintf(stderr, "triax: %s.state saved (q/P %.4f, max |F| %.2e a^2 P); relaxed copy %s after %ld steps "
                   "(q/P %.4f, max |F| %.2e a^2 P)\n", base.c_str(), q, max_force,
                   r["converged"].get<bool>() ? "written" : "NOT converged, not written", r["steps"].get<long>(),
                   r["q_over_P"].get<double>(), r["max_force"].get<double>());
    } else {
      std::fprintf(stderr, "triax: %s.state saved (eps_a %.4e, q/P %.4f, max |F| %.2e a^2 P)\n", base.c_str(),
                   e["eps_a"].get<double>(), q, max_force);
    }
  }
}

int run_triax(const std::string& input, const study::TriaxOptions& o) {
  const auto r = study::run_triax(read_state(input), input, o, {print_triax_event, &g_stop});
  std::fprintf(stderr, "triax: %s after %ld steps (%.1f s); peak q/P %.4f at eps_a %.4g; wrote %s\n",
               md::to_string(r.md.end), r.md.info.iterations, r.md.info.seconds, r.summary["peak_q_over_P"].get<double>(),
               r.summary["eps_a_at_peak"].get<double>(), o.out.c_str());
  if (!r.md.lost_reason.empty())
    std::fprintf(stderr, "triax: stopped: %s; the peak is the one reached while the sample was held\n",
                 r.md.lost_reason.c_str());
  return r.exit_status;
}

}  // namespace

Command add_triax_command(CLI::App& app) {
  struct Args {
    std::string input;
    study::TriaxOptions triax;
  };
  auto a = std::make_shared<Args>();
  auto* cmd = app.add_subcommand("triax", "MD triaxial compression: constant axial strain rate, lateral stresses held");
  cmd->add_option("STATE", a->input, "initial (equilibrium) state")->required();
  add_triax_options(cmd, a->triax);
  return {cmd, [a] { return run_triax(a->input, a->triax); }};
}

}  // namespace qg::cli
