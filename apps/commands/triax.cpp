// triax STATE: the MD triaxial test (SPEC §3), CSV time series and a JSON summary.
#include "commands/command.hpp"
#include "commands/progress.hpp"
#include "quasigran/analysis/packing.hpp"
#include "quasigran/io/state_io.hpp"
#include "quasigran/md/triaxial.hpp"

#include <cstdio>
#include <filesystem>
#include <memory>
#include <ostream>
#include <sstream>
#include <vector>

namespace qg::cli {

namespace fs = std::filesystem;

namespace {

struct TriaxArgs {
  std::string input, out = "triax.csv", state_out;
  std::string reversal_prefix, path_prefix;
  long relax_steps = 0;
  md::TriaxialOptions test;
  double zeta = -1, mu = -1;
  bool ncc = false;
};

// Writes the snapshots the test hands over: PREFIX-K.state (reversal K) or PREFIX-NNNN.state
// (path point NNNN), the raw MD state; with --relax-saved-states also PREFIX-....relaxed.state,
// a copy brought to rest at fixed axial strain. PREFIX.index.csv lists them, rewritten after
// each one (so that an interrupted run keeps its list).
class SnapshotWriter {
 public:
  SnapshotWriter(std::string prefix, double pressure, long relax_steps, md::Settings settings)
      : prefix_(std::move(prefix)), pressure_(pressure), relax_steps_(relax_steps), settings_(settings) {}

  void save(const State& s, const md::TriaxialSnapshot& snap, const md::TriaxialRow& row) {
    char name[64];
    std::snprintf(name, sizeof name, snap.reversal ? "-%d" : "-%04d", snap.index);
    const std::string base = prefix_ + name;
    write_state(s, base + ".state");
    std::size_t sliding = 0;
    for (const auto& c : s.contacts) sliding += c.sliding;
    const Residuals res = residuals(s, pressure_);
    std::ostringstream line;
    line << fs::path(base + ".state").filename().string() << ',' << (snap.reversal ? "reversal" : "path") << ','
         << snap.index << ',' << snap.step << ',' << snap.row << ',' << row.branch;
    for (const double v : {row.time, row.eps_a, row.eps_v, row.sigma1, row.sigma2, row.sigma3, row.q_over_p, row.z,
                           row.z_star})
      line << ',' << format_double(v);
    for (int a = 0; a < 3; ++a) line << ',' << format_double(snap.viscous_stress(a, a));
    line << ',' << s.contacts.size() << ',' << sliding << ',' << format_double(res.max_force) << ','
         << format_double(res.max_torque) << ',' << format_double(row.kinetic_energy);
    if (relax_steps_ > 0) {
      const md::RelaxResult r = md::relax_at_fixed_axial_strain(s, pressure_, relax_steps_, settings_);
      const Residuals rr = residuals(r.state, pressure_);
      const Mat3 sig = contact_stress(r.state) + kinetic_stress(r.state);
      const double q = (sig(0, 0) - 0.5 * (sig(1, 1) + sig(2, 2))) / pressure_;
      std::size_t rsl = 0;
      for (const auto& c : r.state.contacts) rsl += c.sliding;
      std::string rname;
      if (r.converged) {
        rname = base + ".relaxed.state";
        write_state(r.state, rname);
        rname = fs::path(rname).filename().string();
      }
      line << ',' << rname << ',' << r.steps << ',' << format_double(q) << ',' << r.state.contacts.size() << ','
           << rsl << ',' << format_double(rr.max_force) << ',' << format_double(rr.max_torque);
      std::fprintf(stderr, "triax: %s.state saved (q/P %.4f, max |F| %.2e a^2 P); relaxed copy %s after %ld steps "
                   "(q/P %.4f, max |F| %.2e a^2 P)\n", base.c_str(), row.q_over_p, res.max_force,
                   r.converged ? "written" : "NOT converged, not written", r.steps, q, rr.max_force);
    } else {
      line << ",,,,,,,";
      std::fprintf(stderr, "triax: %s.state saved (eps_a %.4e, q/P %.4f, max |F| %.2e a^2 P)\n", base.c_str(),
                   row.eps_a, row.q_over_p, res.max_force);
    }
    lines_.push_back(line.str());
    write_file_atomic(prefix_ + ".index.csv", [&](std::ostream& o) {
      o << "file,kind,index,step,row,branch,time,eps_a,eps_v,sigma_1,sigma_2,sigma_3,q_over_P,z,z_star,viscous_sigma_1,"
           "viscous_sigma_2,viscous_sigma_3,contacts,"
           "sliding,max_force,max_torque,kinetic_energy,relaxed_file,relax_steps,relaxed_q_over_P,relaxed_contacts,"
           "relaxed_sliding,relaxed_max_force,relaxed_max_torque\n";
      for (const auto& l : lines_) o << l << '\n';
    });
  }

 private:
  std::string prefix_;
  double pressure_;
  long relax_steps_;
  md::Settings settings_;
  std::vector<std::string> lines_;
};

void make_parent(const std::string& path, const char* option) {
  const fs::path parent = fs::path(path).parent_path();
  std::error_code ec;
  if (!parent.empty()) fs::create_directories(parent, ec);
  if (ec || (!parent.empty() && !fs::is_directory(parent)))
    throw Error(std::string(option) + ": cannot create directory '" + parent.string() + "'");
}

int run_triax(const TriaxArgs& a) {
  State state = read_state(a.input);
  // Fail before the run, not after it, when the results cannot be written.
  make_parent(a.out, "--out");
  if (!a.reversal_prefix.empty()) make_parent(a.reversal_prefix, "--state-at-reversal");
  if (!a.path_prefix.empty()) make_parent(a.path_prefix, "--save-states-prefix");
  const bool path_snapshots = a.test.snapshot_every > 0 || !a.test.snapshot_at.empty();
  if (path_snapshots && a.path_prefix.empty())
    throw Error("--save-states-every/--save-states-at need --save-states-prefix");
  if (!path_snapshots && !a.path_prefix.empty())
    throw Error("--save-states-prefix needs --save-states-every or --save-states-at");
  if (!a.reversal_prefix.empty() && a.reversal_prefix == a.path_prefix)
    throw Error("--state-at-reversal and --save-states-prefix must differ");
  if (a.mu >= 0) state.material.mu = a.mu;
  if (a.zeta >= 0) state.material.zeta = a.zeta;
  const double P = a.test.pressure > 0 ? a.test.pressure : contact_stress(state).trace() / 3;
  if (P > 0) {
    const Residuals res = residuals(state, P);
    if (res.max_force > 1e-3)
      std::fprintf(stderr, "triax: warning: the initial state is not in equilibrium (max |F|/(a^2 P) = %.2e)\n",
                   res.max_force);
  }
  if (a.relax_steps > 0 && !(state.material.zeta > 0))
    throw Error("--relax-saved-states needs damping: the state's zeta is 0 (give --zeta, e.g. 0.7)");
  md::Settings settings;
  settings.ncc = a.ncc;
  md::TriaxialOptions test = a.test;
  test.stop_requested = &g_stop;
  test.on_start = cli::print_triaxial_start;
  test.on_progress = cli::print_triaxial_progress;
  const double P_test = P > 0 ? P : 1.0;  // run_triaxial refuses P <= 0 itself
  SnapshotWriter at_reversal(a.reversal_prefix, P_test, a.relax_steps, settings);
  SnapshotWriter along_path(a.path_prefix, P_test, a.relax_steps, settings);
  test.snapshot_at_reversals = !a.reversal_prefix.empty();
  if (test.snapshot_at_reversals || path_snapshots)
    test.on_snapshot = [&](const State& s, const md::TriaxialSnapshot& snap, const md::TriaxialRow& row) {
      (snap.reversal ? at_reversal : along_path).save(s, snap, row);
    };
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
               md::to_string(r.end), r.steps, r.wall_seconds, summary["peak_q_over_P"].get<double>(),
               summary["eps_a_at_peak"].get<double>(), a.out.c_str());
  if (!r.lost_reason.empty())
    std::fprintf(stderr, "triax: stopped: %s; the peak is the one reached while the sample was held\n",
                 r.lost_reason.c_str());
  return r.end == md::TriaxialEnd::StrainMax || r.end == md::TriaxialEnd::QBackToZero ? 0 : 2;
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
  cmd->add_option("--state-at-reversal", a->reversal_prefix,
                  "write the state at each load reversal K to PREFIX-K.state (list: PREFIX.index.csv)");
  cmd->add_option("--save-states-every", a->test.snapshot_every,
                  "write the state every this much axial strain travelled (needs --save-states-prefix)")
      ->check(CLI::PositiveNumber);
  cmd->add_option("--save-states-at", a->test.snapshot_at,
                  "write the state where eps_a first passes each of these (increasing) values")
      ->delimiter(',');
  cmd->add_option("--save-states-prefix", a->path_prefix, "path snapshots go to PREFIX-NNNN.state, listed in PREFIX.index.csv");
  cmd->add_option("--relax-saved-states", a->relax_steps,
                  "also write a copy of each saved state relaxed at fixed axial strain (max MD steps), "
                  "PREFIX-....relaxed.state, for the static solver")
      ->check(CLI::PositiveNumber);
  return {cmd, [a] { return run_triax(*a); }};
}

}  // namespace qg::cli
