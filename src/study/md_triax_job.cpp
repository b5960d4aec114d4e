// The triax job (md_jobs.hpp): the MD triaxial test, its snapshots, CSV and JSON summary.
#include "quasigran/analysis/packing.hpp"
#include "quasigran/io/state_io.hpp"
#include "quasigran/study/md_jobs.hpp"
#include "quasigran/study/events.hpp"

#include "option_checks.hpp"

#include <cstdio>
#include <filesystem>
#include <ostream>
#include <sstream>

namespace qg::study {

using nlohmann::json;
namespace fs = std::filesystem;

namespace {

// Writes the snapshots the test hands over: PREFIX-K.state (reversal K) or PREFIX-NNNN.state
// (path point NNNN), the raw MD state; with relax_steps > 0 also PREFIX-....relaxed.state,
// a copy brought to rest at fixed axial strain. PREFIX.index.csv lists them, rewritten after
// each one (so that an interrupted run keeps its list). Each save is reported as an event.
class SnapshotWriter {
 public:
  SnapshotWriter(std::string prefix, double pressure, long relax_steps, md::Settings settings, const Hooks& hooks)
      : prefix_(std::move(prefix)), pressure_(pressure), relax_steps_(relax_steps), settings_(settings),
        hooks_(hooks) {}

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
    json event = {{"stage", "triax"},        {"kind", "snapshot"},         {"file", base + ".state"},
                  {"eps_a", row.eps_a},      {"q_over_P", row.q_over_p}, {"max_force", res.max_force}};
    if (relax_steps_ > 0)
      event["relaxed"] = relax(s, base, line);
    else
      line << ",,,,,,,";
    lines_.push_back(line.str());
    write_file_atomic(prefix_ + ".index.csv", [&](std::ostream& o) {
      o << "file,kind,index,step,row,branch,time,eps_a,eps_v,sigma_1,sigma_2,sigma_3,q_over_P,z,z_star,viscous_sigma_1,"
           "viscous_sigma_2,viscous_sigma_3,contacts,"
           "sliding,max_force,max_torque,kinetic_energy,relaxed_file,relax_steps,relaxed_q_over_P,relaxed_contacts,"
           "relaxed_sliding,relaxed_max_force,relaxed_max_torque\n";
      for (const auto& l : lines_) o << l << '\n';
    });
    if (hooks_.on_progress) hooks_.on_progress(event);
  }

 private:
  // The relaxed copy of snapshot `s`: written when it converged; its index columns appended to
  // `line`; its figures returned for the event.
  json relax(const State& s, const std::string& base, std::ostringstream& line) const {
    const md::RelaxResult r = md::relax_at_fixed_axial_strain(s, pressure_, relax_steps_, settings_);
    const Residuals rr = residuals(r.state, pressure_);
    const Mat3 sig = contact_stress(r.state) + kinetic_stress(r.state);
    const double q = (sig(0, 0) - 0.5 * (sig(1, 1) + sig(2, 2))) / pressure_;
    std::size_t rsl = 0;
    for (const auto& c : r.state.contacts) rsl += c.sliding;
    std::string rname;
    if (r.info.ok()) {
      rname = base + ".relaxed.state";
      write_state(r.state, rname);
      rname = fs::path(rname).filename().string();
    }
    line << ',' << rname << ',' << r.info.iterations << ',' << format_double(q) << ',' << r.state.contacts.size() << ','
         << rsl << ',' << format_double(rr.max_force) << ',' << format_double(rr.max_torque);
    return {{"converged", r.info.ok()}, {"steps", r.info.iterations}, {"q_over_P", q}, {"max_force", rr.max_force}};
  }

  std::string prefix_;
  double pressure_;
  long relax_steps_;
  md::Settings settings_;
  const Hooks& hooks_;
  std::vector<std::string> lines_;
};

void make_parent(const std::string& path, const char* option) {
  const fs::path parent = fs::path(path).parent_path();
  std::error_code ec;
  if (!parent.empty()) fs::create_directories(parent, ec);
  if (ec || (!parent.empty() && !fs::is_directory(parent)))
    throw Error(std::string(option) + ": cannot create directory '" + parent.string() + "'");
}

// The checks of the options, before anything runs.
void check_triax_values(const TriaxOptions& a) {
  using detail::require_in;
  using detail::require_non_negative;
  using detail::require_positive;
  require_in("--inertia", a.inertia, 1e-7, 1.0);
  require_in("--strain-max", a.strain_max, 1e-9, 0.5);
  if (a.pressure < 0) detail::bad_value("--pressure", "positive (or 0: the state's mean stress)", a.pressure);
  if (a.zeta) require_in("--zeta", *a.zeta, 0.0, 1.0);
  if (a.mu) require_non_negative("--mu", *a.mu);
  if (a.record_strain < 0) detail::bad_value("--record-strain", "positive (or 0: automatic)", a.record_strain);
  require_in("--control-bandwidth", a.control_bandwidth, 1e-3, 10.0);
  require_positive("--max-steps", a.max_steps);
  if (a.save_states_every < 0) detail::bad_value("--save-states-every", "positive (or 0: none)", a.save_states_every);
  if (a.relax_saved_states < 0) detail::bad_value("--relax-saved-states", "positive (or 0: none)", a.relax_saved_states);
}

void check_triax_options(const TriaxOptions& a, bool path_snapshots) {
  check_triax_values(a);
  // Fail before the run, not after it, when the results cannot be written.
  make_parent(a.out, "--out");
  if (!a.state_at_reversal.empty()) make_parent(a.state_at_reversal, "--state-at-reversal");
  if (!a.save_states_prefix.empty()) make_parent(a.save_states_prefix, "--save-states-prefix");
  if (path_snapshots && a.save_states_prefix.empty())
    throw Error("--save-states-every/--save-states-at need --save-states-prefix");
  if (!path_snapshots && !a.save_states_prefix.empty())
    throw Error("--save-states-prefix needs --save-states-every or --save-states-at");
  if (!a.state_at_reversal.empty() && a.state_at_reversal == a.save_states_prefix)
    throw Error("--state-at-reversal and --save-states-prefix must differ");
}

}  // namespace

TriaxJobResult run_triax(State state, const std::string& input, const TriaxOptions& a, const Hooks& hooks) {
  const bool path_snapshots = a.save_states_every > 0 || !a.save_states_at.empty();
  check_triax_options(a, path_snapshots);
  if (a.mu) state.material.mu = *a.mu;
  if (a.zeta) state.material.zeta = *a.zeta;
  const double P = a.pressure > 0 ? a.pressure : contact_stress(state).trace() / 3;
  if (P > 0) {
    const Residuals res = residuals(state, P);
    if (res.max_force > 1e-3 && hooks.on_progress)
      hooks.on_progress({{"stage", "triax"}, {"kind", "warning"}, {"max_force", res.max_force}});
  }
  if (a.relax_saved_states > 0 && !(state.material.zeta > 0))
    throw Error("--relax-saved-states needs damping: the state's zeta is 0 (give --zeta, e.g. 0.7)");
  md::Settings settings;
  settings.ncc = a.ncc;
  md::TriaxialSettings test;
  test.inertia = a.inertia;
  test.strain_max = a.strain_max;
  test.reverse_at = a.reverse_at;
  test.pressure = a.pressure;
  test.record_strain = a.record_strain;
  test.control_bandwidth = a.control_bandwidth;
  test.max_steps = a.max_steps;
  test.snapshot_every = a.save_states_every;
  test.snapshot_at = a.save_states_at;
  events::forward_triaxial(test, hooks);
  const double P_test = P > 0 ? P : 1.0;  // run_triaxial refuses P <= 0 itself
  SnapshotWriter at_reversal(a.state_at_reversal, P_test, a.relax_saved_states, settings, hooks);
  SnapshotWriter along_path(a.save_states_prefix, P_test, a.relax_saved_states, settings, hooks);
  test.snapshot_at_reversals = !a.state_at_reversal.empty();
  if (test.snapshot_at_reversals || path_snapshots)
    test.on_snapshot = [&](const State& s, const md::TriaxialSnapshot& snap, const md::TriaxialRow& row) {
      (snap.reversal ? at_reversal : along_path).save(s, snap, row);
    };
  TriaxJobResult r;
  r.md = md::run_triaxial(state, test, settings);

  const fs::path path(a.out);
  const std::string stem = (path.parent_path() / path.stem()).string();
  r.records = triaxial_table(r.md.rows);
  write_csv(r.records, a.out);
  json& summary = r.summary;
  summary = r.md.summary();
  summary["input"] = input;
  summary["inertia_number"] = a.inertia;
  summary["ncc"] = a.ncc;
  summary["zeta"] = state.material.zeta;
  summary["mu"] = state.material.mu;
  summary["grains"] = state.grains.size();
  summary["csv"] = a.out;
  write_file_atomic(stem + ".summary.json", [&](std::ostream& o) { o << summary.dump(2) << '\n'; });
  if (!a.state_out.empty()) write_state(state, a.state_out);
  r.exit_status = r.md.end == md::TriaxialEnd::StrainMax || r.md.end == md::TriaxialEnd::QBackToZero ? 0 : 2;
  r.state = std::move(state);
  return r;
}

}  // namespace qg::study
