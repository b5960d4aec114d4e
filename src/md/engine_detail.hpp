#pragma once
// What md::Engine's translation units share: the fixed reduction blocks, the clock, the spin
// wait of the step scheduler and the one place gathered pair forces are summed.
#include "quasigran/md/engine.hpp"

#include <atomic>
#include <cstddef>
#include <thread>

#include <omp.h>

namespace qg::md::detail {

// Fixed reduction blocks, of pairs and of grains: every sum is taken per block and the blocks
// are added in order, so results do not depend on the thread count or on the work split.
// Grain blocks are small so that the split can move in steps of ~1.5% of a 4000-grain packing.
constexpr std::size_t kChunk = 256, kGrainChunk = 64;
// Steps between two moves of the work split (WorkSplit::end_step): long enough to average out
// timer noise (a 4000-grain step is ~0.1-0.3 ms), short enough to follow a vCPU that slows down.
constexpr int kBalanceWindow = 64;

inline std::size_t chunk_count(std::size_t n, std::size_t chunk = kChunk) { return (n + chunk - 1) / chunk; }

// Seconds on a monotonic clock (omp_get_wtime: a vDSO call, ~20 ns).
inline double now() { return omp_get_wtime(); }

// Until a counter another thread raises reaches `target`: spin (the others are usually
// microseconds away), then yield, since with more threads than cores the thread waited for may
// need this one's core to get there. The spin has no PAUSE: a hypervisor's pause-loop exiting
// can take a vCPU that runs PAUSE in a loop off its core, which slows the whole step on a busy
// host (docs/md-engine.md, "Threads and determinism").
inline void spin_until(const std::atomic<long>& counter, long target) {
  for (long spins = 0; counter.load(std::memory_order_acquire) < target; ++spins)
    if (spins > 4000) std::this_thread::yield();
}

// Gather entries [b, e) of a grain of radius rk added to F and T, in entry order. The only
// place these sums are written, so that a sum continued by another thread (Engine::lead_) is
// bitwise the sum one thread takes.
inline void add_entries(const PairList& P, int b, int e, double rk, Vec3& F, Vec3& T) {
  for (int q = b; q < e; ++q) {
    const PairList::Result& o = P.results[static_cast<std::size_t>(P.entry[q] >> 1)];
    const Vec3 f = o.force();
    if (P.entry[q] & 1) F += f;
    else F -= f;
    T -= (rk - 0.5 * o.h) * o.torque_axis();  // torque -(R - h/2) n x ft
  }
}

}  // namespace qg::md::detail
