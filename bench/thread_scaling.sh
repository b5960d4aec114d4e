#!/bin/bash
# Issue 2's 1 -> 2 thread speed-up of the MD engine against what the machine allows at that
# moment: ROUNDS rounds of (core_probe: the speed-ups of an FMA loop with no memory traffic and of
# a cache-resident streaming loop, nothing shared;
# md_throughput --only-threads 1; md_throughput --only-threads 2), one after the other, on the
# 4000-grain benchmark packing. Prints one line per round and the medians.
# Usage: bench/thread_scaling.sh [ROUNDS]   (after cmake --build build)
set -euo pipefail
cd "$(dirname "$0")/.."
ROUNDS=${1:-10}
B=build/bin
md() { "$B/md_throughput" --grains 4000 --steps 3000 --cache build/bench-packing-4000.state --only-threads "$1" \
         2>/dev/null | sed -n 's/.*"particle_steps_per_s": \([0-9.e+]*\).*/\1/p'; }
for r in $(seq 1 "$ROUNDS"); do
  line=$("$B/core_probe")
  probe=$(echo "$line" | sed -n 's/.*"speedup": \([0-9.]*\).*/\1/p')
  stream=$(echo "$line" | sed -n 's/.*"stream_speedup": \([0-9.]*\).*/\1/p')
  one=$(md 1); two=$(md 2)
  echo "$r $probe $one $two $stream"
done | awk '{ s = $4 / $3; printf "round %d: core_probe fma %.2f, stream %.2f | MD 1 thread %.3e, 2 threads %.3e: speed-up %.2f\n", $1, $2, $5, $3, $4, s;
              p[NR] = $2; q[NR] = $5; m[NR] = s; one[NR] = $3; two[NR] = $4 }
       function median(a, n,   i, j, t) { for (i = 1; i <= n; i++) for (j = i + 1; j <= n; j++) if (a[j] < a[i]) { t = a[i]; a[i] = a[j]; a[j] = t }
                                         return n % 2 ? a[(n + 1) / 2] : (a[n / 2] + a[n / 2 + 1]) / 2 }
       END { n = NR; printf "medians over %d rounds: core_probe fma %.2f, stream %.2f, MD 1 thread %.3e, 2 threads %.3e, MD speed-up %.2f\n", n, median(p, n), median(q, n), median(one, n), median(two, n), median(m, n) }'
