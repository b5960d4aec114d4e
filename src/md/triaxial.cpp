#include "quasigran/md/triaxial.hpp"

#include "quasigran/analysis/packing.hpp"
#include "quasigran/io/state_io.hpp"

#include <optional>
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <ostream>

namespace qg::md {

const char* to_string(TriaxialEnd e) {
  switch (e) {
    case TriaxialEnd::StrainMax: return "strain_max";
    case TriaxialEnd::QBackToZero: return "q_back_to_zero";
    case TriaxialEnd::MaxSteps: return "max_steps";
    case TriaxialEnd::Stopped: return "stopped";
    case TriaxialEnd::SampleLost: return "sample_lost";
  }
  return "?";
}

Status to_status(TriaxialEnd e) {
  switch (e) {
    case TriaxialEnd::StrainMax:
    case TriaxialEnd::QBackToZero: return Status::Success;
    case TriaxialEnd::MaxSteps: return Status::BudgetExhausted;
    case TriaxialEnd::Stopped: return Status::Stopped;
    case TriaxialEnd::SampleLost: return Status::Rejected;
  }
  return Status::InvalidInput;
}

double voigt_axis_modulus(const State& s, int a) {
  const HertzMindlin law = HertzMindlin::from(s.material);
  double sum = 0;
  for (const auto& c : s.contacts) {
    const Vec3 r = s.cell.min_image(s.grains.x[c.j] - s.grains.x[c.i]);
    const PairGeometry g = pair_geometry(r, s.grains.r[c.i], s.grains.r[c.j]);
    if (g.h <= 0) continue;
    const double kn = law.normal.stiffness(g.h, g.r_eff);
    sum += kn * std::pow(g.n[a] * r[a], 2);
  }
  return sum / s.cell.volume();
}

namespace {

// The part of the MD stress (engine.stress(): the total pair forces) that a State does not hold:
// (1/V) sum over touching pairs of (f - fn_el n - ft) (x) r, the viscous normal forces (with the
// clipping of the total normal force at zero).
Mat3 viscous_stress(const Engine& engine, const State& s) {
  const PairList& p = engine.pairs();
  Mat3 sum = Mat3::Zero();
  for (std::size_t k = 0; k < p.size(); ++k) {
    if (!p.is_touching(k)) continue;
    const Vec3 n = p.normal(k), ft(p.ft[0][k], p.ft[1][k], p.ft[2][k]);
    const Vec3 r = s.cell.min_image(s.grains.x[p.j[k]] - s.grains.x[p.i[k]]);
    sum += (p.results[k].force() - p.results[k].fn_el * n - ft) * r.transpose();
  }
  return sum / s.cell.volume();
}

// Where the loading goes next: direction +1 shortens axis 1.
struct Branches {
  std::vector<double> reverse_at;
  std::size_t next = 0;
  int direction = +1;
  int index = 0;
  // Flips when eps_a has passed the next reversal point in the current direction.
  bool update(double eps_a) {
    if (next >= reverse_at.size()) return false;
    const double target = reverse_at[next];
    if ((direction > 0 && eps_a >= target) || (direction < 0 && eps_a <= target)) {
      direction = -direction;
      ++next;
      ++index;
      return true;
    }
    return false;
  }
};

// Why the sample can no longer be held at this row (TriaxialSettings::lost_stress_error and
// min_coordination), or "" while it is.
std::string sample_lost(const TriaxialRow& r, double P, const TriaxialSettings& o) {
  const double lateral = std::max(std::abs(r.sigma2 - P), std::abs(r.sigma3 - P)) / P;
  char buf[200] = "";
  if (lateral > o.lost_stress_error)
    std::snprintf(buf, sizeof buf, "lateral stress %.3g P off its target at eps_a %.6g (tolerance %.3g P): the "
                  "control lost the sample", lateral, r.eps_a, o.lost_stress_error);
  else if (r.z < o.min_coordination)
    std::snprintf(buf, sizeof buf, "force-carrying coordination z = %.3g below %.3g at eps_a %.6g: the contact "
                  "network has come apart", r.z, o.min_coordination, r.eps_a);
  return buf;
}

}  // namespace

std::string format_triaxial_start(const TriaxialStart& s) {
  char line[256];
  std::snprintf(line, sizeof line,
                "triax: P %.4g Pa, T %.3g s, rate %.3g /s, lateral Voigt modulus %.4g Pa (%.0f P), wave crossing %.3g s",
                s.pressure, s.inertial_time, s.rate, s.lateral_modulus, s.lateral_modulus / s.pressure,
                s.wave_crossing);
  return line;
}

std::string format_triaxial_progress(const TriaxialProgress& p) {
  char line[256];
  std::snprintf(line, sizeof line, "triax: eps_a %.4e  q/P %.4f  eps_v %.3e  %.3g steps/s  ~%.0f s left", p.eps_a,
                p.q_over_p, p.eps_v, p.steps_per_second, p.seconds_left);
  return line;
}

namespace {

// Refuses options no test can run with, naming the option.
void check_triaxial_options(const TriaxialSettings& o) {
  if (!(o.inertia > 0) || !std::isfinite(o.inertia)) throw Error("triax: the inertia number must be positive");
  if (!(o.strain_max > 0) || o.strain_max >= 1) throw Error("triax: the maximum strain must be in (0, 1)");
  for (std::size_t k = 0; k < o.reverse_at.size(); ++k) {
    const double e = o.reverse_at[k];
    if (!(e > -1 && e < 1)) throw Error("triax: reversal strain out of range");
    // Reversal points alternate: a loading branch ends above where the previous unloading ended.
    if (k > 0 && ((k % 2 == 1 && e >= o.reverse_at[k - 1]) || (k % 2 == 0 && e <= o.reverse_at[k - 1])))
      throw Error("triax: --reverse-at points must alternate (down, up, down...): " + std::to_string(e));
    if (k % 2 == 0 && e >= o.strain_max) throw Error("triax: a load reversal beyond --strain-max");
  }
  if (!(o.snapshot_every >= 0) || !std::isfinite(o.snapshot_every))
    throw Error("triax: the snapshot strain interval must be positive");
  for (std::size_t k = 0; k < o.snapshot_at.size(); ++k) {
    const double e = o.snapshot_at[k];
    if (!(e > 0 && e < o.strain_max)) throw Error("triax: snapshot strain out of (0, strain max): " + std::to_string(e));
    if (k > 0 && !(e > o.snapshot_at[k - 1])) throw Error("triax: snapshot strains must increase");
  }
}

// When the test hands over a path snapshot: every snapshot_every of axial strain travelled (both
// directions count) and, on the first loading branch, where eps_a first passes each snapshot_at.
class PathSnapshots {
 public:
  explicit PathSnapshots(const TriaxialSettings& o) : o_(o), next_every_(o.snapshot_every) {}
  // After each step: true when a snapshot is due at axial strain eps on branch `branch`.
  bool due(double eps, int branch) {
    travelled_ += std::abs(eps - eps_prev_);
    eps_prev_ = eps;
    bool now = false;
    if (o_.snapshot_every > 0 && travelled_ >= next_every_) {
      now = true;
      while (next_every_ <= travelled_) next_every_ += o_.snapshot_every;
    }
    if (branch == 0 && next_at_ < o_.snapshot_at.size() && eps >= o_.snapshot_at[next_at_]) {
      now = true;
      while (next_at_ < o_.snapshot_at.size() && eps >= o_.snapshot_at[next_at_]) ++next_at_;
    }
    return now;
  }
  int next_index() { return ++taken_; }

 private:
  const TriaxialSettings& o_;
  double travelled_ = 0, eps_prev_ = 0, next_every_;
  std::size_t next_at_ = 0;
  int taken_ = 0;
};

// Why the test ends after this step, if it does: the sample lost, the strain reached, the
// deviator back to zero on an unloading branch, the step budget, the stop flag.
std::optional<TriaxialEnd> test_end(const TriaxialResult& out, const TriaxialSettings& o, int direction, double eps,
                                    double q, long steps) {
  if (!out.lost_reason.empty()) return TriaxialEnd::SampleLost;
  if (direction > 0 && eps >= o.strain_max) return TriaxialEnd::StrainMax;
  if (direction < 0 && q <= 0) return TriaxialEnd::QBackToZero;
  if (steps >= o.max_steps) return TriaxialEnd::MaxSteps;
  if (o.stop_requested && *o.stop_requested) return TriaxialEnd::Stopped;
  return std::nullopt;
}

}  // namespace

TriaxialResult run_triaxial(State& state, const TriaxialSettings& o, Settings settings) {
  check_triaxial_options(o);
  const double P = o.pressure > 0 ? o.pressure : contact_stress(state).trace() / 3;
  if (!(P > 0)) throw Error("triax: the state carries no pressure (give --pressure)");

  // Lateral PI controller (see the header).
  const double M = 0.5 * (voigt_axis_modulus(state, 1) + voigt_axis_modulus(state, 2));
  if (!(M > 0)) throw Error("triax: the state has no load-bearing contacts");
  const double wave_speed = std::sqrt(M / (solid_fraction(state) * state.material.density));
  const double tau = std::max(state.cell.L[1], state.cell.L[2]) / wave_speed;
  const double w = o.control_bandwidth / tau;

  settings.pressure_scale = P;
  Engine engine(state, settings);
  const double T = engine.inertial_time(P);
  const double rate = o.inertia / T;
  if (o.progress_seconds > 0 && o.on_start) o.on_start({P, T, rate, M, tau});
  for (int ax = 0; ax < 3; ++ax) engine.set_axis(ax, {AxisMode::StrainRate, ax == 0 ? rate : 0.0});

  TriaxialResult out;
  out.pressure = P;
  const Vec3 L_start = state.cell.L;
  const double V_start = state.cell.volume();
  const double record = o.record_strain > 0 ? o.record_strain : std::min(1e-5, o.strain_max / 1000);
  Branches br{o.reverse_at};
  double eps_branch_start = 0, eps_last = 0, t_last = state.time;
  double u[3] = {0, 0, 0};
  const long first_step = engine.steps();
  PathSnapshots snapshots(o);

  const auto strain_a = [&] { return (L_start[0] - state.cell.L[0]) / L_start[0]; };
  const auto add_row = [&] {
    engine.write_back();
    const Coordination z = coordination(state);
    std::size_t sliding = 0;
    for (const auto& c : state.contacts) sliding += c.sliding;
    const Mat3 s = engine.stress();
    TriaxialRow r;
    r.time = state.time;
    r.eps_a = strain_a();
    r.eps_v = (V_start - state.cell.volume()) / V_start;
    r.sigma1 = s(0, 0);
    r.sigma2 = s(1, 1);
    r.sigma3 = s(2, 2);
    r.q_over_p = (s(0, 0) - 0.5 * (s(1, 1) + s(2, 2))) / P;
    r.z = z.z;
    r.z_star = z.z_star;
    r.sliding_fraction = state.contacts.empty() ? 0.0 : static_cast<double>(sliding) / static_cast<double>(state.contacts.size());
    r.kinetic_energy = engine.kinetic_energy();
    r.inertia = state.time > t_last ? std::abs(r.eps_a - eps_last) / (state.time - t_last) * T : 0.0;
    r.branch = br.index;
    out.rows.push_back(r);
    eps_last = r.eps_a;
    t_last = state.time;
    if (out.lost_reason.empty()) {
      out.lost_reason = sample_lost(r, P, o);
      if (out.lost_reason.empty()) out.held_rows = out.rows.size();
    }
  };

  using clock = std::chrono::steady_clock;
  const auto start = clock::now();
  auto last_report = start;
  add_row();
  while (true) {
    const Mat3 s = engine.stress();
    const double dt = engine.dt();
    for (int ax = 1; ax < 3; ++ax) {
      const double e = (P - s(ax, ax)) / M;
      u[ax] += dt * 0.25 * w * w * e;
      engine.set_axis(ax, {AxisMode::StrainRate, u[ax] + w * e});
    }
    engine.step();
    const double eps = strain_a();
    // Rows: geometric spacing from each branch start (5% of the distance), capped by `record`,
    // so that the initial tangent of every branch is sampled finely.
    const double spacing = std::clamp(0.05 * std::abs(eps - eps_branch_start), 0.01 * record, record);
    if (std::abs(eps - eps_last) >= spacing) add_row();
    if (br.update(eps)) {
      if (out.rows.back().time != state.time) add_row();
      out.rows.back().branch = br.index;  // the reversal point starts the new branch
      eps_branch_start = eps;
      // The snapshot keeps the control of the step that led to it (the rate flips after).
      if (o.snapshot_at_reversals && o.on_snapshot)
        o.on_snapshot(state, {true, br.index, engine.steps() - first_step, out.rows.size() - 1, viscous_stress(engine, state)},
                      out.rows.back());
      engine.set_axis(0, {AxisMode::StrainRate, br.direction * rate});
    }
    if (snapshots.due(eps, br.index) && o.on_snapshot) {
      if (out.rows.back().time != state.time) add_row();
      o.on_snapshot(state, {false, snapshots.next_index(), engine.steps() - first_step, out.rows.size() - 1,
                            viscous_stress(engine, state)},
                    out.rows.back());
    }
    const double q = s(0, 0) - 0.5 * (s(1, 1) + s(2, 2));
    if (const auto end = test_end(out, o, br.direction, eps, q, engine.steps() - first_step)) {
      out.end = *end;
      break;
    }
    if (o.progress_seconds > 0 && (engine.steps() & 255) == 0) {
      const auto now = clock::now();
      if (std::chrono::duration<double>(now - last_report).count() >= o.progress_seconds) {
        last_report = now;
        const double wall = std::chrono::duration<double>(now - start).count();
        const double sps = static_cast<double>(engine.steps() - first_step) / wall;
        // Time left if the remaining strain is covered at the current rate (reversals ignored).
        const double left = std::abs(o.strain_max - eps) / (rate * dt) / sps;
        if (o.on_progress) o.on_progress({eps, q / P, out.rows.back().eps_v, sps, left});
      }
    }
  }
  if (out.rows.back().time != state.time) add_row();
  out.dt = engine.dt();
  out.contacts_created = static_cast<std::size_t>(engine.contacts_created());
  out.info = {to_status(out.end), out.lost_reason.empty() ? to_string(out.end) : out.lost_reason,
              engine.steps() - first_step, std::chrono::duration<double>(clock::now() - start).count()};
  return out;
}

namespace {
// Applies the axial strain `strain` through the strain rate at the inertia number `inertia`
// (axis 1's rate from then on 0); returns the MD steps run, at most max_steps, fewer when `stop`
// is raised.
long apply_axial_strain(Engine& engine, const State& s, double pressure, double strain, double inertia,
                        long max_steps, long chunk, const std::atomic<bool>* stop) {
  const double rate = inertia / engine.inertial_time(pressure);
  const double L0 = s.cell.L[0];
  long steps = 0;
  while (steps < max_steps && !(stop && *stop)) {
    const double left = std::abs(strain) - std::abs((L0 - s.cell.L[0]) / L0);
    if (left <= 0) break;
    const long n = std::min(chunk, max_steps - steps);
    // The last chunk at the rate that ends on the strain (within the compounding, O(strain^2)).
    const double r = std::min(rate, left / (static_cast<double>(n) * engine.dt()));
    engine.set_axis(0, {AxisMode::StrainRate, std::copysign(r, strain)});
    engine.run(n);
    steps += n;
    if (r < rate) break;
  }
  engine.set_axis(0, {AxisMode::StrainRate, 0.0});
  return steps;
}
}  // namespace

RelaxResult relax_at_fixed_axial_strain(const State& snapshot, double pressure, long max_steps, Settings settings,
                                        double force_tol, double strain, double inertia,
                                        const std::atomic<bool>* stop) {
  if (!(pressure > 0)) throw Error("relax: the lateral stress must be positive");
  if (strain != 0 && !(inertia > 0)) throw Error("relax: the loading's inertia number must be positive");
  const auto start = std::chrono::steady_clock::now();
  RelaxResult out;
  out.info.status = Status::BudgetExhausted;
  long steps = 0;
  out.state = snapshot;
  State& s = out.state;
  s.control.axis[0] = {AxisMode::StrainRate, 0.0};
  for (int ax = 1; ax < 3; ++ax) s.control.axis[ax] = {AxisMode::Stress, pressure};
  settings.pressure_scale = pressure;
  Engine engine(s, settings);
  constexpr long kCheck = 50;
  if (strain != 0) steps = apply_axial_strain(engine, s, pressure, strain, inertia, max_steps, kCheck, stop);
  while (true) {
    if (stop && *stop) {
      out.info.status = Status::Stopped;
      break;
    }
    out.report = engine.equilibrium();
    const auto& r = out.report;
    if (r.force < force_tol && r.torque < force_tol && r.stress < r.stress_tol) {
      out.info.status = Status::Success;
      break;
    }
    if (steps >= max_steps) break;
    const long n = std::min(kCheck, max_steps - steps);
    engine.run(n);
    steps += n;
  }
  engine.write_back();
  out.info.iterations = steps;
  out.info.message = out.info.ok()                          ? "at rest"
                     : out.info.status == Status::Stopped ? "stop requested after " + std::to_string(steps) + " steps"
                                                          : "not at rest after " + std::to_string(steps) + " steps";
  out.info.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  return out;
}

double branch_tangent_modulus(const std::vector<TriaxialRow>& rows, int branch, double pressure,
                              double window) {
  const TriaxialRow* first = nullptr;
  double n = 0, se = 0, sq = 0, see = 0, seq = 0;
  for (const auto& r : rows) {
    if (r.branch != branch) continue;
    if (!first) first = &r;
    const double dq = (r.q_over_p - first->q_over_p) * pressure;
    // Leave out the first fifth of the window: the inertial start-up of the branch.
    if (std::abs(dq) > window * pressure) break;
    if (std::abs(dq) < 0.2 * window * pressure) continue;
    const double e = r.eps_a;
    n += 1;
    se += e;
    sq += dq;
    see += e * e;
    seq += e * dq;
  }
  const double den = n * see - se * se;
  return n >= 3 && den > 0 ? (n * seq - se * sq) / den : std::nan("");
}

nlohmann::json TriaxialResult::summary() const {
  nlohmann::json j;
  j["pressure"] = pressure;
  j["end_reason"] = to_string(end);
  j["status"] = to_string(info.status);
  j["lost_reason"] = lost_reason.empty() ? nlohmann::json(nullptr) : nlohmann::json(lost_reason);
  j["steps"] = info.iterations;
  j["wall_seconds"] = info.seconds;
  j["time_step"] = dt;
  j["contacts_created"] = contacts_created;
  // Peak and dilatancy onset on the first loading branch.
  double peak = -1e300, eps_peak = 0, ev_max = -1e300, eps_ev_max = 0;
  std::size_t last0 = 0;
  // The peak of the first loading branch while the sample was held (TriaxialSettings).
  const std::size_t held = lost_reason.empty() ? rows.size() : held_rows;
  for (std::size_t k = 0; k < held && rows[k].branch == 0; ++k) {
    last0 = k;
    if (rows[k].q_over_p > peak) peak = rows[k].q_over_p, eps_peak = rows[k].eps_a;
    if (rows[k].eps_v > ev_max) ev_max = rows[k].eps_v, eps_ev_max = rows[k].eps_a;
  }
  j["peak_q_over_P"] = peak;
  j["eps_a_at_peak"] = eps_peak;
  // Onset of dilatancy: where eps_v (contraction positive) stops growing. Null while it still grows.
  if (!rows.empty() && eps_ev_max < rows[last0].eps_a) {
    j["dilatancy_onset_eps_a"] = eps_ev_max;
    j["max_contraction_eps_v"] = ev_max;
  } else {
    j["dilatancy_onset_eps_a"] = nullptr;
  }
  constexpr double kWindow = 0.05;
  j["tangent_window_q_over_P"] = {0.2 * kWindow, kWindow};
  const auto modulus = [&](int b) -> nlohmann::json {
    const double m = branch_tangent_modulus(rows, b, pressure, kWindow);
    return std::isfinite(m) ? nlohmann::json(m) : nlohmann::json(nullptr);
  };
  j["initial_tangent_modulus"] = modulus(0);
  nlohmann::json rev = nlohmann::json::array();
  const int branches = rows.empty() ? 0 : rows.back().branch;
  for (int b = 1; b <= branches; ++b) {
    for (const auto& r : rows)
      if (r.branch == b) {
        rev.push_back({{"eps_a", r.eps_a}, {"q_over_P", r.q_over_p}, {"tangent_modulus", modulus(b)}});
        break;
      }
  }
  j["reversals"] = rev;
  double max_lat = 0, sum_i = 0;
  std::size_t n_i = 0;
  for (const auto& r : rows) {
    max_lat = std::max({max_lat, std::abs(r.sigma2 - pressure), std::abs(r.sigma3 - pressure)});
    if (r.inertia > 0) sum_i += r.inertia, ++n_i;
  }
  j["max_lateral_stress_error_over_P"] = max_lat / pressure;
  j["mean_inertia_number"] = n_i ? sum_i / static_cast<double>(n_i) : 0.0;
  return j;
}

void write_triaxial_csv(const std::vector<TriaxialRow>& rows, const std::string& path) {
  write_file_atomic(path, [&](std::ostream& out) {
    out << "time,eps_a,eps_v,sigma_1,sigma_2,sigma_3,q_over_P,z,z_star,sliding_fraction,"
           "kinetic_energy,inertia_number,branch\n";
    for (const auto& r : rows) {
      for (const double v : {r.time, r.eps_a, r.eps_v, r.sigma1, r.sigma2, r.sigma3, r.q_over_p, r.z,
                             r.z_star, r.sliding_fraction, r.kinetic_energy, r.inertia})
        out << format_double(v) << ',';
      out << r.branch << '\n';
    }
  });
}

}  // namespace qg::md
