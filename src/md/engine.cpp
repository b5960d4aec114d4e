#include "quasigran/md/engine.hpp"

#include "quasigran/md/contact_batch.hpp"

#include <algorithm>
#include <cmath>

#include <omp.h>

namespace qg::md {

namespace {

// Fixed reduction blocks, of pairs and of grains: every sum is taken per block and the blocks
// are added in order, so results do not depend on the thread count or on the work split.
// Grain blocks are small so that the split can move in steps of ~1.5% of a 4000-grain packing.
constexpr std::size_t kChunk = 256, kGrainChunk = 64;
// Steps between two moves of the work split (WorkSplit::end_step): long enough to average out
// timer noise (a 4000-grain step is ~0.1-0.3 ms), short enough to follow a vCPU that slows down.
constexpr int kBalanceWindow = 64;

std::size_t chunk_count(std::size_t n, std::size_t chunk = kChunk) { return (n + chunk - 1) / chunk; }

// Seconds on a monotonic clock (omp_get_wtime: a vDSO call, ~20 ns).
double now() { return omp_get_wtime(); }

}  // namespace

Engine::Engine(State& state, Settings settings) : state_(state), settings_(settings) {
  const auto& g = state_.grains;
  const std::size_t n = g.size();
  if (n == 0) throw Error("MD: the state has no grains");
  set_material(state_.material);
  mass_.resize(n);
  inv_mass_.resize(n);
  inv_inertia_.resize(n);
  double sum_d = 0, sum_m = 0;
  min_mass_ = 1e300;
  for (std::size_t k = 0; k < n; ++k) {
    mass_[k] = sphere_mass(g.r[k], state_.material.density);
    inv_mass_[k] = 1.0 / mass_[k];
    inv_inertia_[k] = 1.0 / sphere_inertia(g.r[k], mass_[k]);
    sum_d += 2 * g.r[k];
    sum_m += mass_[k];
    min_mass_ = std::min(min_mass_, mass_[k]);
    max_radius_ = std::max(max_radius_, g.r[k]);
  }
  mean_diameter_ = sum_d / static_cast<double>(n);
  mean_mass_ = sum_m / static_cast<double>(n);
  cutoff_ = 2 * max_radius_ + settings_.skin * mean_diameter_;
  for (int a = 0; a < 3; ++a)
    if (state_.cell.L[a] <= 2 * cutoff_)
      throw Error("MD: cell edge " + std::to_string(a + 1) + " is too short for the grains (" +
                  std::to_string(state_.cell.L[a]) + " <= 2 x (2 R_max + skin)); use a larger cell");
  force_.assign(n, Vec3::Zero());
  torque_.assign(n, Vec3::Zero());
  displacement_.assign(n, Vec3::Zero());

  // Pair list, seeded with the state's contacts and their history.
  PairList given;
  given.resize(state_.contacts.size());
  auto contacts = state_.contacts;
  std::sort(contacts.begin(), contacts.end(),
            [](const Contact& a, const Contact& b) { return a.i != b.i ? a.i < b.i : a.j < b.j; });
  for (std::size_t c = 0; c < contacts.size(); ++c) {
    const auto& k = contacts[c];
    given.i[c] = k.i;
    given.j[c] = k.j;
    const PairGeometry geo = pair_geometry(state_.cell.min_image(g.x[k.j] - g.x[k.i]), g.r[k.i], g.r[k.j]);
    ContactHistory h;
    h.n = geo.n;
    h.ft = k.ft;
    h.kt = law_.tangential.stiffness(law_.normal.stiffness(geo.h, geo.r_eff));
    h.touching = geo.h > 0;
    h.sliding = k.sliding;
    given.set_history(c, h);
  }
  if (settings_.ncc) {
    pairs_ = std::move(given);
  } else {
    pairs_ = build_pairs(g.x, state_.cell, cutoff_);
    pairs_.inherit_history(given);
  }
  pairs_.group_touching_first(kChunk);
  pairs_.build_gather_index(n);
  set_pair_constants(pairs_);
  cell_at_build_ = state_.cell.L;
  compute_forces_and_kick(0.0, 0.0);  // the state's own forces: no increment of the tangential history
  derive_pressure_scale();
}

void Engine::set_material(const Material& material) {
  state_.material = material;
  law_ = HertzMindlin::from(material);
  frictional_ = material.mu > 0;
}

void Engine::set_control(const Control& control) {
  state_.control = control;
  derive_pressure_scale();
}

void Engine::derive_pressure_scale() {
  pressure_scale_ = settings_.pressure_scale;
  if (pressure_scale_ <= 0)
    for (const auto& a : state_.control.axis)
      if (a.mode == AxisMode::Stress) pressure_scale_ = std::max(pressure_scale_, std::abs(a.value));
  if (pressure_scale_ <= 0) pressure_scale_ = std::abs(stress().trace() / 3);
  if (settings_.dt > 0) {
    dt_ = settings_.dt;
  } else {
    if (pressure_scale_ <= 0)
      throw Error("MD: no pressure scale: give a stress-controlled axis or Settings::pressure_scale");
    const double r_eff = 0.25 * mean_diameter_;
    const double f_ref = settings_.reference_force * pressure_scale_ * mean_diameter_ * mean_diameter_;
    kn_reference_ = law_.normal.stiffness(law_.normal.deflection(f_ref, r_eff), r_eff);
    update_time_step(0.0);
  }
}

void Engine::update_time_step(double kn_max) {
  if (settings_.dt > 0) return;
  dt_ = settings_.dt_safety * std::sqrt(min_mass_ / std::max(kn_max, kn_reference_));
}

void Engine::update_strain_rate() {
  const double P = pressure_scale_;
  const double rate_max = P > 0 ? settings_.control_inertia * std::sqrt(mean_diameter_ * P / mean_mass_) : 0;
  const Mat3 s = stress();
  for (int a = 0; a < 3; ++a) {
    const auto& ctl = state_.control.axis[a];
    if (ctl.mode == AxisMode::StrainRate) {
      eps_dot_[a] = ctl.value;
    } else {
      const double err = P > 0 ? (ctl.value - s(a, a)) / P : 0.0;
      eps_dot_[a] = std::abs(err) < settings_.control_deadband
                        ? 0.0
                        : std::clamp(settings_.control_gain * err, -1.0, 1.0) * rate_max;
    }
  }
}

bool Engine::needs_rebuild(double max_displacement) const {
  if (settings_.ncc) return false;
  const double s_min = (state_.cell.L.cwiseQuotient(cell_at_build_)).minCoeff();
  return s_min * (cutoff_ - 2 * max_displacement) <= 2 * max_radius_;
}

void Engine::rebuild() {
  PairList fresh = build_pairs(state_.grains.x, state_.cell, cutoff_);
  fresh.inherit_history(pairs_);
  fresh.group_touching_first(kChunk);
  fresh.build_gather_index(state_.grains.size());
  set_pair_constants(fresh);
  pairs_ = std::move(fresh);
  std::fill(displacement_.begin(), displacement_.end(), Vec3::Zero());
  cell_at_build_ = state_.cell.L;
  ++rebuilds_;
}

void Engine::step() {
  auto& g = state_.grains;
  const double dt = dt_, hdt = 0.5 * dt_;
  update_strain_rate();
  const Vec3 stretch = Vec3::Ones() - dt * eps_dot_;
  state_.cell.L = state_.cell.L.cwiseProduct(stretch);
  const int threads = prepare_split();
  // One parallel region per step: half kick and drift, the list check, pair forces, gather and
  // half kick, ordered by two barriers. Each thread works on its own contiguous blocks
  // (WorkSplit), the same from step to step.
#pragma omp parallel num_threads(threads)
  {
    const int t = omp_get_thread_num(), team = omp_get_num_threads();
    const double t0 = now();
    double max_d2 = 0;
    const auto mine = grain_split_.range(t, team);
    const std::size_t n = g.size();
    for (std::size_t k = mine.begin * kGrainChunk; k < std::min(n, mine.end * kGrainChunk); ++k) {
      g.v[k] += hdt * inv_mass_[k] * force_[k];
      g.w[k] += hdt * inv_inertia_[k] * torque_[k];
      const Vec3 du = dt * g.v[k];
      displacement_[k] += du;
      max_d2 = std::max(max_d2, displacement_[k].squaredNorm());
      g.x[k] = state_.cell.wrap((g.x[k] + du).cwiseProduct(stretch));
    }
    thread_max_[t].value = max_d2;
    const double t_drift = now();
#pragma omp barrier
    // Every thread takes the same decision from the same maximum: no barrier unless the list
    // is rebuilt (rarely), by one thread.
    double max_all = 0;
    for (int k = 0; k < team; ++k) max_all = std::max(max_all, thread_max_[k].value);
    if (needs_rebuild(std::sqrt(max_all))) {
#pragma omp barrier
      // (all threads have decided before the list and the reference cell change)
#pragma omp single
      {
        rebuild();
        begin_reductions();
        pair_split_.resize(threads, chunk_count(pairs_.size()));
      }
    }
    const double t1 = now();
    pair_force_chunks(dt, pair_split_.range(t, team));
    const double t_pair = now();
#pragma omp barrier
    const double t2 = now();
    gather_chunks(hdt, mine);
    const double t3 = now();
    pair_split_.record(t, t_pair - t1);
    grain_split_.record(t, (t_drift - t0) + (t3 - t2));
    ThreadTimes& clock = thread_times_[t];
    clock.drift += t_drift - t0;
    clock.pairs += t_pair - t1;
    clock.gather += t3 - t2;
    clock.waiting += (t1 - t_drift) + (t2 - t_pair);
  }
  end_split_step();
  finish_reductions(dt);
  state_.time += dt;
  ++steps_;
}

int Engine::prepare_split() {
  const int threads = std::max(omp_get_max_threads(), 1);
  if (static_cast<int>(thread_max_.size()) < threads) {
    thread_max_.resize(static_cast<std::size_t>(threads));
    thread_times_.resize(static_cast<std::size_t>(threads));
  }
  pair_split_.resize(threads, chunk_count(pairs_.size()));
  grain_split_.resize(threads, chunk_count(state_.grains.size(), kGrainChunk));
  return threads;
}

void Engine::end_split_step() {
  pair_split_.end_step(kBalanceWindow);
  grain_split_.end_step(kBalanceWindow);
}

void Engine::set_thread_shares(const std::vector<double>& shares) {
  prepare_split();
  pair_split_.set_shares(shares);
  grain_split_.set_shares(shares);
}

void Engine::set_pair_constants(PairList& P) const {
  const auto& r = state_.grains.r;
  for (std::size_t p = 0; p < P.size(); ++p) {
    const int a = P.i[p], b = P.j[p];
    P.ri[p] = r[a];
    P.rj[p] = r[b];
    P.r_eff[p] = reduced_radius(r[a], r[b]);
    P.m_red[p] = 1.0 / (inv_mass_[a] + inv_mass_[b]);
  }
}

void Engine::begin_reductions() {
  const std::size_t pair_chunks = chunk_count(pairs_.size()),
                    grain_chunks = chunk_count(state_.grains.size(), kGrainChunk);
  chunk_virial_.resize(pair_chunks);
  chunk_max_.resize(pair_chunks);
  chunk_created_.resize(pair_chunks);
  chunk_kinetic_.resize(grain_chunks);
}

void Engine::finish_reductions(double dt) {
  virial_.setZero();
  double kn_max = 0;
  for (std::size_t c = 0; c < chunk_virial_.size(); ++c) {
    virial_ += chunk_virial_[c];
    kn_max = std::max(kn_max, chunk_max_[c]);
    if (dt > 0) contacts_created_ += chunk_created_[c];
  }
  if (kn_max > kn_reference_) update_time_step(kn_max);
  kinetic_tensor_.setZero();
  for (const auto& k : chunk_kinetic_) kinetic_tensor_ += k;
}

void Engine::compute_forces_and_kick(double dt, double hdt) {
  begin_reductions();
  const int threads = prepare_split();
#pragma omp parallel num_threads(threads)
  {
    const int t = omp_get_thread_num(), team = omp_get_num_threads();
    pair_force_chunks(dt, pair_split_.range(t, team));
#pragma omp barrier
    gather_chunks(hdt, grain_split_.range(t, team));
  }
  finish_reductions(dt);
}

void Engine::pair_force_chunks(double dt, WorkSplit::Range blocks) {
  using namespace simd;
  constexpr std::size_t W = kLanes;
  static_assert(kChunk % W == 0 && PairList::kPad % W == 0);
  const Cell& cell = state_.cell;
  PairList& P = pairs_;
  const std::size_t m = P.size();
  const Vec3 inv_L = cell.L.cwiseInverse();
  const bool friction = frictional_;
  const HertzMindlin law = law_;
  const Vec3 eps = eps_dot_;
  const Vec3* x = state_.grains.x.data();
  const Vec3* v = state_.grains.v.data();
  const Vec3* w = state_.grains.w.data();
  const int* pi = P.i.data();
  const int* pj = P.j.data();
  const double *p_ri = P.ri.data(), *p_rj = P.rj.data(), *p_reff = P.r_eff.data(), *p_mred = P.m_red.data();
  double *p_ft[3] = {P.ft[0].data(), P.ft[1].data(), P.ft[2].data()},
         *p_n[3] = {P.n[0].data(), P.n[1].data(), P.n[2].data()};
  double *p_kt = P.kt.data(), *p_touching = P.touching.data(), *p_sliding = P.sliding.data();
  PairList::Result* p_out = P.results.data();

  for (std::size_t c = blocks.begin; c < blocks.end; ++c) {
    Pd vir[3][3] = {};
    Pd kn_max = Pd{};
    long created = 0;
    const std::size_t end = std::min(m, (c + 1) * kChunk);
    for (std::size_t p = c * kChunk; p < end; p += W) {
      // Lane k is pair p + k; lanes past the end of the list are padding (zero radii).
      int ia[W], ib[W];
      const int* pa = pi + p;
      const int* pb = pj + p;
      if (p + W > m) {
        for (std::size_t k = 0; k < W; ++k) {
          ia[k] = p + k < m ? pi[p + k] : 0;
          ib[k] = p + k < m ? pj[p + k] : 0;
        }
        pa = ia;
        pb = ib;
      }
      // The j grains two batches ahead: indexed loads, which no hardware prefetcher sees. In a
      // 2-thread run those near the split are the other core's lines, slow to come (+15% at 2
      // threads on the benchmark VM, nothing on 1: docs/benchmarks.md).
      if (p + 3 * W <= m) {
        const int* ahead = pj + p + 2 * W;
        for (std::size_t k = 0; k < W; ++k) {
          __builtin_prefetch(x + ahead[k]);
          __builtin_prefetch(v + ahead[k]);
          __builtin_prefetch(w + ahead[k]);
        }
      }
      BatchInput in;
      in.ri = load(p_ri + p);
      in.rj = load(p_rj + p);
      Pd xa[3], xb[3];
      gather3(x, pa, xa);
      gather3(x, pb, xb);
      Pd r[3];
      for (int a = 0; a < 3; ++a) {  // Cell::min_image with 1/L
        const Pd d = xb[a] - xa[a];
        const Pd q = d * inv_L[a];
        r[a] = d - cell.L[a] * simd::trunc(q + select(q >= 0.0, splat(0.5), splat(-0.5)));
      }
      in.r = {r[0], r[1], r[2]};
      BatchHistory hist;
      hist.touching = mask_of(load(p_touching + p));
      const Pd reach = in.ri + in.rj;
      if (!any(hist.touching | (dot(in.r, in.r) < reach * reach))) continue;  // apart, and were
      Pd va[3], vb[3], wa[3], wb[3];
      gather3(v, pa, va);
      gather3(v, pb, vb);
      gather3(w, pa, wa);
      gather3(w, pb, wb);
      in.dv = {vb[0] - va[0] - eps[0] * r[0], vb[1] - va[1] - eps[1] * r[1], vb[2] - va[2] - eps[2] * r[2]};
      in.wi = {wa[0], wa[1], wa[2]};
      in.wj = {wb[0], wb[1], wb[2]};
      in.r_eff = load(p_reff + p);
      in.m_red = load(p_mred + p);
      hist.ft = {load(p_ft[0] + p), load(p_ft[1] + p), load(p_ft[2] + p)};
      hist.n = {load(p_n[0] + p), load(p_n[1] + p), load(p_n[2] + p)};
      hist.kt = load(p_kt + p);
      hist.sliding = mask_of(load(p_sliding + p));
      const Pm was = hist.touching;
      const BatchResponse out = qg::update_contact(law, friction, in, dt, hist);  // the law on Pd lanes
      // Lanes of pairs that are apart and were get the same values back (history zero except in
      // a state's own contacts that start open, which keep what they had, as before).
      const Pm keep = ~(was | hist.touching);
      const Pd fx[3] = {out.f.x, out.f.y, out.f.z}, tx[3] = {out.t.x, out.t.y, out.t.z},
               ftx[3] = {hist.ft.x, hist.ft.y, hist.ft.z}, nx[3] = {hist.n.x, hist.n.y, hist.n.z};
      for (int a = 0; a < 3; ++a) {
        store(p_ft[a] + p, select(keep, load(p_ft[a] + p), ftx[a]));
        store(p_n[a] + p, select(keep, load(p_n[a] + p), nx[a]));
        for (int b = 0; b < 3; ++b) vir[a][b] += fx[a] * r[b];
      }
      store(p_kt + p, select(keep, load(p_kt + p), hist.kt));
      store(p_sliding + p, select(keep, load(p_sliding + p), flag_of(hist.sliding)));
      store(p_touching + p, flag_of(hist.touching));
      for (std::size_t k = 0; k < W; ++k)  // lanes to records (a transpose)
        p_out[p + k] = {{fx[0][k], fx[1][k], fx[2][k]}, {tx[0][k], tx[1][k], tx[2][k]}, out.h[k], out.fn_el[k]};
      kn_max = simd::max(kn_max, out.kn);
      created += count(~was & hist.touching);
    }
    // Lane sums in a fixed order: the result depends on the chunk only.
    Mat3 virial;
    for (int a = 0; a < 3; ++a)
      for (int b = 0; b < 3; ++b) {
        double sum = 0;
        for (std::size_t k = 0; k < W; ++k) sum += vir[a][b][k];
        virial(a, b) = sum;
      }
    double kmax = 0;
    for (std::size_t k = 0; k < W; ++k) kmax = std::max(kmax, kn_max[k]);
    chunk_virial_[c] = virial;
    chunk_max_[c] = kmax;
    chunk_created_[c] = created;
  }
}

void Engine::gather_chunks(double hdt, WorkSplit::Range blocks) {
  auto& g = state_.grains;
  const PairList& P = pairs_;
  const std::size_t n = g.size();
  for (std::size_t c = blocks.begin; c < blocks.end; ++c) {
    Mat3 kinetic = Mat3::Zero();
    for (std::size_t k = c * kGrainChunk; k < std::min(n, (c + 1) * kGrainChunk); ++k) {
      Vec3 F = Vec3::Zero(), T = Vec3::Zero();
      const double rk = g.r[k];
      for (int e = P.first[k]; e < P.first[k + 1]; ++e) {
        const int p = P.entry[e] >> 1;
        const PairList::Result& o = P.results[p];
        const Vec3 f = o.force();
        if (P.entry[e] & 1) F += f;
        else F -= f;
        T -= (rk - 0.5 * o.h) * o.torque_axis();  // torque -(R - h/2) n x ft
      }
      force_[k] = F;
      torque_[k] = T;
      g.v[k] += hdt * inv_mass_[k] * F;
      g.w[k] += hdt * inv_inertia_[k] * T;
      kinetic.noalias() += mass_[k] * g.v[k] * g.v[k].transpose();
    }
    chunk_kinetic_[c] = kinetic;
  }
}

double Engine::kinetic_energy() const {
  const auto& g = state_.grains;
  double e = 0;
  for (std::size_t k = 0; k < g.size(); ++k)
    e += 0.5 * mass_[k] * g.v[k].squaredNorm() + 0.5 / inv_inertia_[k] * g.w[k].squaredNorm();
  return e;
}

double Engine::equilibrium_kinetic_energy() const {
  const auto& g = state_.grains;
  const auto& P = pairs_;
  double e = 0;
  for (std::size_t k = 0; k < g.size(); ++k) {
    e += 0.5 * mass_[k] * g.v[k].squaredNorm();
    int touching = 0;
    for (int q = P.first[k]; q < P.first[k + 1]; ++q) touching += P.is_touching(P.entry[q] >> 1);
    if (touching >= 2) e += 0.5 / inv_inertia_[k] * g.w[k].squaredNorm();
  }
  return e;
}

std::size_t Engine::contact_count() const {
  return static_cast<std::size_t>(
      std::count_if(pairs_.touching.begin(), pairs_.touching.begin() + static_cast<long>(pairs_.size()),
                    [](double t) { return t != 0.0; }));
}

EquilibriumReport Engine::equilibrium() const {
  EquilibriumReport rep;
  const double a = mean_diameter_, P = pressure_scale_;
  // Net elastic force on each grain: the viscous normal forces, which vanish with the
  // velocities, are left out, so that a packing passes only when its contact forces balance.
  std::vector<Vec3> elastic = force_;
  for (std::size_t p = 0; p < pairs_.size(); ++p) {
    if (!pairs_.is_touching(p)) continue;
    const Vec3 n = pairs_.normal(p);
    const Vec3 f = pairs_.results[p].fn_viscous(n) * n;
    elastic[pairs_.i[p]] += f;
    elastic[pairs_.j[p]] -= f;
  }
  double f2 = 0, t2 = 0;
  for (std::size_t k = 0; k < force_.size(); ++k) {
    f2 = std::max(f2, elastic[k].squaredNorm());
    t2 = std::max(t2, torque_[k].squaredNorm());
  }
  rep.force = std::sqrt(f2) / (a * a * P);
  rep.torque = std::sqrt(t2) / (a * a * a * P);
  rep.kinetic = equilibrium_kinetic_energy() / static_cast<double>(force_.size()) / (P * a * a * a);
  const Mat3 s = stress();
  for (int ax = 0; ax < 3; ++ax)
    if (state_.control.axis[ax].mode == AxisMode::Stress)
      rep.stress = std::max(rep.stress, std::abs(s(ax, ax) - state_.control.axis[ax].value) / P);
  return rep;
}

void Engine::write_back() {
  auto& out = state_.contacts;
  out.clear();
  for (std::size_t p = 0; p < pairs_.size(); ++p) {
    if (!pairs_.is_touching(p)) continue;
    const ContactHistory h = pairs_.history(p);
    Contact c;
    c.i = pairs_.i[p];
    c.j = pairs_.j[p];
    c.h = pairs_.results[p].h;
    c.fn = pairs_.results[p].fn_el;
    c.ft = h.ft;
    c.sliding = h.sliding;
    out.push_back(c);
  }
  // In (i, j) order, as a State lists them (the engine's list is grouped by touching).
  std::sort(out.begin(), out.end(), [](const Contact& a, const Contact& b) { return a.i != b.i ? a.i < b.i : a.j < b.j; });
}

}  // namespace qg::md
