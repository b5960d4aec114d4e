// The force kernel of md::Engine: the Hertz-Mindlin law on SIMD batches of pairs
// (pair_force_blocks) and the per-grain gather of the pair results with the first velocity
// half-step (gather_blocks). Kept apart from the scheduler in engine.cpp.
#include "engine_detail.hpp"
#include "quasigran/md/contact_batch.hpp"

#include <algorithm>
#include <cmath>

namespace qg::md {

using namespace detail;

namespace {

// What the force kernel reads and writes, as raw pointers taken once per step.
struct KernelArrays {
  const Vec3 *x, *v, *w;           // grains: positions, velocities, spins
  const int *pi, *pj;              // pairs: grain indices
  const double *ri, *rj, *r_eff, *m_red;
  double *ft[3], *n[3], *kt, *touching, *sliding;  // pair history (SoA)
  PairList::Result* out;           // per-pair force records, for the gather
  std::size_t m;                   // pairs in the list
};

// The block sums of one chunk of pairs.
struct ChunkSums {
  simd::Pd vir[3][3] = {};
  simd::Pd kn_max{};
  long created = 0;
};

// Pairs [p, p + kLanes): the contact law on SIMD lanes, history and force records written back,
// the chunk's virial, largest stiffness and new contacts accumulated.
[[gnu::always_inline]] inline void force_batch(const KernelArrays& A, std::size_t p, const Cell& cell,
                                               const Vec3& inv_L, const Vec3& eps, const HertzMindlin& law,
                                               bool friction, double dt, ChunkSums& sums) {
  using namespace simd;
  constexpr std::size_t W = kLanes;
  // Lane k is pair p + k; lanes past the end of the list are padding (zero radii).
  int ia[W], ib[W];
  const int* pa = A.pi + p;
  const int* pb = A.pj + p;
  if (p + W > A.m) {
    for (std::size_t k = 0; k < W; ++k) {
      ia[k] = p + k < A.m ? A.pi[p + k] : 0;
      ib[k] = p + k < A.m ? A.pj[p + k] : 0;
    }
    pa = ia;
    pb = ib;
  }
  // The j grains two batches ahead: indexed loads, which no hardware prefetcher sees. In a
  // 2-thread run those near the split are the other core's lines, slow to come (docs/benchmarks.md).
  if (p + 3 * W <= A.m) {
    const int* ahead = A.pj + p + 2 * W;
    for (std::size_t k = 0; k < W; ++k) {
      __builtin_prefetch(A.x + ahead[k]);
      __builtin_prefetch(A.v + ahead[k]);
      __builtin_prefetch(A.w + ahead[k]);
    }
  }
  BatchInput in;
  in.ri = load(A.ri + p);
  in.rj = load(A.rj + p);
  Pd xa[3], xb[3];
  gather3(A.x, pa, xa);
  gather3(A.x, pb, xb);
  Pd r[3];
  // The separations' minimum image: Cell::min_image's rule, on the lanes.
  for (int a = 0; a < 3; ++a) r[a] = min_image_component(xb[a] - xa[a], cell.L[a], inv_L[a]);
  in.r = {r[0], r[1], r[2]};
  BatchHistory hist;
  hist.touching = mask_of(load(A.touching + p));
  const Pd reach = in.ri + in.rj;
  if (!any(hist.touching | (dot(in.r, in.r) < reach * reach))) return;  // apart, and were
  Pd va[3], vb[3], wa[3], wb[3];
  gather3(A.v, pa, va);
  gather3(A.v, pb, vb);
  gather3(A.w, pa, wa);
  gather3(A.w, pb, wb);
  in.dv = {vb[0] - va[0] - eps[0] * r[0], vb[1] - va[1] - eps[1] * r[1], vb[2] - va[2] - eps[2] * r[2]};
  in.wi = {wa[0], wa[1], wa[2]};
  in.wj = {wb[0], wb[1], wb[2]};
  in.r_eff = load(A.r_eff + p);
  in.m_red = load(A.m_red + p);
  hist.ft = {load(A.ft[0] + p), load(A.ft[1] + p), load(A.ft[2] + p)};
  hist.n = {load(A.n[0] + p), load(A.n[1] + p), load(A.n[2] + p)};
  hist.kt = load(A.kt + p);
  hist.sliding = mask_of(load(A.sliding + p));
  const Pm was = hist.touching;
  const BatchResponse out = qg::update_contact(law, friction, in, dt, hist);  // the law on Pd lanes
  // Lanes of pairs that are apart and were get the same values back (history zero except in
  // a state's own contacts that start open, which keep what they had, as before).
  const Pm keep = ~(was | hist.touching);
  const Pd fx[3] = {out.f.x, out.f.y, out.f.z}, tx[3] = {out.t.x, out.t.y, out.t.z},
           ftx[3] = {hist.ft.x, hist.ft.y, hist.ft.z}, nx[3] = {hist.n.x, hist.n.y, hist.n.z};
  for (int a = 0; a < 3; ++a) {
    store(A.ft[a] + p, select(keep, load(A.ft[a] + p), ftx[a]));
    store(A.n[a] + p, select(keep, load(A.n[a] + p), nx[a]));
    for (int b = 0; b < 3; ++b) sums.vir[a][b] += fx[a] * r[b];
  }
  store(A.kt + p, select(keep, load(A.kt + p), hist.kt));
  store(A.sliding + p, select(keep, load(A.sliding + p), flag_of(hist.sliding)));
  store(A.touching + p, flag_of(hist.touching));
  for (std::size_t k = 0; k < W; ++k)  // lanes to records (a transpose)
    A.out[p + k] = {{fx[0][k], fx[1][k], fx[2][k]}, {tx[0][k], tx[1][k], tx[2][k]}, out.h[k], out.fn_el[k]};
  sums.kn_max = simd::max(sums.kn_max, out.kn);
  sums.created += count(~was & hist.touching);
}

}  // namespace

double Engine::pair_force_blocks(double dt, const ThreadPlan& plan, int t, int team) {
  using namespace simd;
  constexpr std::size_t W = kLanes;
  static_assert(kChunk % W == 0 && PairList::kPad % W == 0);
  const Cell& cell = state_.cell;
  PairList& P = pairs_;
  const Vec3 inv_L = cell.L.cwiseInverse();
  const bool friction = frictional_;
  const HertzMindlin law = law_;
  const Vec3 eps = eps_dot_;
  const KernelArrays A{state_.grains.x.data(), state_.grains.v.data(), state_.grains.w.data(),
                       P.i.data(), P.j.data(), P.ri.data(), P.rj.data(), P.r_eff.data(), P.m_red.data(),
                       {P.ft[0].data(), P.ft[1].data(), P.ft[2].data()},
                       {P.n[0].data(), P.n[1].data(), P.n[2].data()},
                       P.kt.data(), P.touching.data(), P.sliding.data(), P.results.data(), P.size()};

  std::size_t next_foreign = 0;
  bool drifted = false;  // all other threads' grains have moved: their lines are final
  double waited = 0;
  for (std::size_t at = 0; at < plan.pair_blocks.size(); ++at) {
    if (!drifted && at == plan.own_pair_blocks) {
      waited = sched_.wait_drifted(t, team);
      drifted = true;
    } else if (!drifted && next_foreign < plan.foreign_grains.size()) {
      drifted = sched_.others_drifted(t, team);
    }
    const std::size_t c = plan.pair_blocks[at];
    ChunkSums sums;
    const std::size_t end = std::min(A.m, (c + 1) * kChunk);
    for (std::size_t p = c * kChunk; p < end; p += W) {
      // The other threads' grains this thread's pairs read, one per batch once they have moved
      // (a line fetched before would be taken back by the owner's write): by the blocks that
      // need them, most are in this core's cache.
      if (drifted && next_foreign < plan.foreign_grains.size()) {
        const int k = plan.foreign_grains[next_foreign++];
        __builtin_prefetch(A.x + k, 0, 2);
        __builtin_prefetch(A.v + k, 0, 2);
        __builtin_prefetch(A.w + k, 0, 2);
      }
      force_batch(A, p, cell, inv_L, eps, law, friction, dt, sums);
    }
    // Lane sums in a fixed order: the result depends on the chunk only.
    Mat3 virial;
    for (int a = 0; a < 3; ++a)
      for (int b = 0; b < 3; ++b) {
        double sum = 0;
        for (std::size_t k = 0; k < W; ++k) sum += sums.vir[a][b][k];
        virial(a, b) = sum;
      }
    double kmax = 0;
    for (std::size_t k = 0; k < W; ++k) kmax = std::max(kmax, sums.kn_max[k]);
    chunk_virial_[c] = virial;
    chunk_max_[c] = kmax;
    chunk_created_[c] = sums.created;
  }
  return waited;
}

double Engine::gather_blocks(double hdt, const ThreadPlan& plan, int t, int team) {
  auto& g = state_.grains;
  const PairList& P = pairs_;
  const std::size_t n = g.size();
  double waited = 0;
  Ahead ahead;
  for (std::size_t at = 0; at < plan.grain_blocks.size(); ++at) {
    if (at == plan.own_grain_blocks) waited = sched_.wait_pairs_done(t, team);
    const std::size_t c = plan.grain_blocks[at];
    Mat3 kinetic = Mat3::Zero();
    for (std::size_t k = c * kGrainChunk; k < std::min(n, (c + 1) * kGrainChunk); ++k) {
      Vec3 F = Vec3::Zero(), T = Vec3::Zero();
      int from = P.first[k];
      if (const StepScheduler::GatherLead lead = sched_.lead(k); lead.count > 0) {  // go on from the other thread's sum
        const StepScheduler::PartialSum& sum = sched_.lead_sum(lead.slot);
        F = sum.force;
        T = sum.torque;
        from += lead.count;
      }
      add_entries(P, from, P.first[k + 1], g.r[k], F, T);
      force_[k] = F;
      torque_[k] = T;
      g.v[k] += hdt * inv_mass_[k] * F;
      g.w[k] += hdt * inv_inertia_[k] * T;
      kinetic.noalias() += mass_[k] * g.v[k] * g.v[k].transpose();
      ahead.displacement2 = std::max(ahead.displacement2, displacement_[k].squaredNorm());
      ahead.velocity2 = std::max(ahead.velocity2, g.v[k].squaredNorm());
      ahead.acceleration2 = std::max(ahead.acceleration2, (inv_mass_[k] * F).squaredNorm());
    }
    chunk_kinetic_[c] = kinetic;
  }
  ahead_[t] = ahead;
  return waited;
}

}  // namespace qg::md
