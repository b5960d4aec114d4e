// What two threads can gain on this machine at all: every thread runs the same FMA-bound loop
// (128 independent lanes, no memory traffic, no sharing), once with 1 thread and once with 2.
// Speed-up = 2 x t(1 thread) / t(2 threads): 2.0 on two free cores; less when the single thread
// runs at a higher (boost) clock than two, or when the two vCPUs share a core. It bounds the MD
// engine's 1 -> 2 thread speed-up measured at the same moment (bench/thread_scaling.sh).
// Usage: core_probe [ITERATIONS]   (default 8e9 lane-updates per thread)
#include <omp.h>

#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <initializer_list>

int main(int argc, char** argv) {
  const long n = argc > 1 ? std::atol(argv[1]) : 8000000000L;
  double seconds[2] = {0, 0};
  for (int threads : {1, 2}) {
    double sink = 0;
    const auto t0 = std::chrono::steady_clock::now();
#pragma omp parallel num_threads(threads) reduction(+ : sink)
    {
      double a[128];
      for (int k = 0; k < 128; ++k) a[k] = 1.0 + 1e-9 * (k + omp_get_thread_num());
      for (long i = 0; i < n / 128; ++i)
#pragma omp simd
        for (int k = 0; k < 128; ++k) a[k] = a[k] * 0.999999999 + 1e-9;
      for (int k = 0; k < 128; ++k) sink += a[k];
    }
    seconds[threads - 1] = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    if (sink != sink) return 1;  // keeps the loop
  }
  std::printf("{\"seconds_1_thread\": %.4f, \"seconds_2_threads\": %.4f, \"speedup\": %.3f}\n", seconds[0],
              seconds[1], 2 * seconds[0] / seconds[1]);
  return 0;
}
