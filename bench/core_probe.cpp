// What two threads can gain on this machine at all, for two kinds of work with no sharing:
// - "fma": every thread runs the same FMA-bound loop (128 independent lanes, no memory traffic);
// - "stream": every thread streams over its own two arrays of 256 KB (a = 0.5 a + 1e-9 b), cache
//   resident, as the MD loops read and write per-grain and per-pair arrays.
// Each is timed with 1 thread, then with 2 (each doing the 1-thread work); speed-up = 2 x t(1) /
// t(2 threads, the slower). 2.0 on two independent cores; less when the lone thread runs at a
// higher (boost) clock, or when the two vCPUs share caches or bandwidth. It bounds the MD
// engine's 1 -> 2 thread speed-up measured at the same moment (bench/thread_scaling.sh).
// - "roundtrip_ns": two threads bounce one cache line (an atomic counter) back and forth; the time
//   of one round trip is what a line written by one core and read by the other costs at the
//   least. The MD step passes the grains and pairs at the threads' boundary that way, every step.
// - "fork_join_us": an empty 2-thread parallel region, opened and closed (what a parallel region
//   per MD step costs); "counter_barrier_us": the two threads of one region meeting at a pair of
//   step counters (what md::Engine::run pays per step instead).
// - "synced_fma_speedup": the FMA loop cut into chunks of ~50 us, the two threads meeting at step
//   counters after each chunk, as the MD step's threads do every step. Equal to "speedup" on two
//   cores the host leaves alone; lower when it takes a vCPU away now and then, since each such
//   pause of one thread stalls the other at the next meeting. What no split of the MD work can
//   win back.
// Usage: core_probe   (prints one JSON line)
#include <omp.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cstdio>
#include <initializer_list>
#include <vector>

namespace {

// Each thread runs `chunks` chunks of the FMA loop (128 independent lanes, `per_chunk`
// iterations each, no memory traffic); with `meet`, the threads meet at step counters after each
// chunk, as the MD step's threads do every step. Seconds for the whole.
double fma_seconds(int threads, long chunks, long per_chunk, bool meet) {
  struct alignas(64) Counter {
    std::atomic<long> value{0};
  };
  static Counter reached[2];
  reached[0].value = reached[1].value = 0;
  double sink = 0;
  const auto t0 = std::chrono::steady_clock::now();
#pragma omp parallel num_threads(threads) reduction(+ : sink)
  {
    const int t = omp_get_thread_num();
    double a[128];
    for (int k = 0; k < 128; ++k) a[k] = 1.0 + 1e-9 * (k + t);
    for (long c = 1; c <= chunks; ++c) {
      for (long i = 0; i < per_chunk; ++i)
#pragma omp simd
        for (int k = 0; k < 128; ++k) a[k] = a[k] * 0.999999999 + 1e-9;
      if (meet && threads == 2) {
        reached[t].value.store(c, std::memory_order_release);
        while (reached[1 - t].value.load(std::memory_order_acquire) < c) {
        }
      }
    }
    for (int k = 0; k < 128; ++k) sink += a[k];
  }
  const double s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  return sink == sink ? s : -1;  // the sink keeps the loop
}

// ~0.2 s of FMA work per thread, in 4000 chunks of ~50 us.
constexpr long kFmaChunks = 4000, kFmaPerChunk = 20000;

double stream_seconds(int threads) {
  const std::size_t n = 256 * 1024 / sizeof(double);
  const int reps = 20000;
  double slowest = 0, sink = 0;
#pragma omp parallel num_threads(threads) reduction(max : slowest) reduction(+ : sink)
  {
    std::vector<double> a(n, 1.0), b(n, 2.0);  // first touch by the thread that uses them
#pragma omp barrier
    const auto t0 = std::chrono::steady_clock::now();
    for (int r = 0; r < reps; ++r)
      for (std::size_t i = 0; i < n; ++i) a[i] = 0.5 * a[i] + 1e-9 * b[i];
    slowest = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    sink += a[n / 2];
  }
  return sink == sink ? slowest : -1;
}

double roundtrip_ns() {
  alignas(64) static std::atomic<long> flag{0};
  flag = 0;
  const long rounds = 200000;
  double seconds = 0;
#pragma omp parallel num_threads(2)
  {
    const bool first = omp_get_thread_num() == 0;
#pragma omp barrier
    const auto t0 = std::chrono::steady_clock::now();
    for (long k = 0; k < rounds; ++k) {
      if (first) {
        flag.store(2 * k + 1, std::memory_order_release);
        while (flag.load(std::memory_order_acquire) != 2 * k + 2) {
        }
      } else {
        while (flag.load(std::memory_order_acquire) != 2 * k + 1) {
        }
        flag.store(2 * k + 2, std::memory_order_release);
      }
    }
    if (first) seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  }
  return seconds / static_cast<double>(rounds) * 1e9;
}

double fork_join_us() {
  const int rounds = 20000;
  static volatile int sink = 0;
  const auto t0 = std::chrono::steady_clock::now();
  for (int k = 0; k < rounds; ++k) {
#pragma omp parallel num_threads(2)
    if (omp_get_thread_num() == 1) sink = k;
  }
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count() / rounds * 1e6;
}

}  // namespace

int main() {
  const double f1 = fma_seconds(1, kFmaChunks, kFmaPerChunk, false), f2 = fma_seconds(2, kFmaChunks, kFmaPerChunk, false);
  const double m1 = fma_seconds(1, kFmaChunks, kFmaPerChunk, true), m2 = fma_seconds(2, kFmaChunks, kFmaPerChunk, true);
  const double s1 = stream_seconds(1), s2 = stream_seconds(2);
  const long meetings = 20000;  // with no work between them: what one meeting costs
  const double barrier_us = fma_seconds(2, meetings, 0, true) / static_cast<double>(meetings) * 1e6;
  std::printf("{\"fma_1\": %.4f, \"fma_2\": %.4f, \"speedup\": %.3f, \"stream_1\": %.4f, \"stream_2\": %.4f, "
              "\"stream_speedup\": %.3f, \"roundtrip_ns\": %.1f, \"fork_join_us\": %.2f, \"counter_barrier_us\": %.2f, "
              "\"synced_fma_speedup\": %.3f}\n",
              f1, f2, 2 * f1 / f2, s1, s2, 2 * s1 / s2, roundtrip_ns(), fork_join_us(), barrier_us, 2 * m1 / m2);
  return 0;
}
