#!/bin/bash
# Issue 2's 1 -> 2 thread speed-up of the MD engine, against what the machine allows at that
# moment. ROUNDS rounds, each of:
#   core_probe                          speed-ups of an FMA loop and of a cache-resident stream
#                                       (nothing shared): what the two vCPUs give perfect code;
#                                       of the FMA loop with the threads meeting every ~50 us
#                                       (what host preemption costs synchronized threads); and
#                                       the round trip of a cache line between the cores;
#   md_throughput --only-threads 1      pinned to vCPU 0, then to vCPU 1 (taskset): the two vCPUs
#                                       of this VM are not always equal for the MD step;
#   md_throughput --only-threads 2      threads bound one per core (OMP_PROC_BIND=true
#                                       OMP_PLACES=cores, as OpenMPI binds LAMMPS's ranks), then
#                                       unbound (the OS places them).
# The speed-up is taken against the FASTER of the two 1-thread runs of the round (the
# conservative ratio), and "ceiling" = (r0 + r1) / max(r0, r1) is what perfect balancing with no
# overhead could reach on the two vCPUs as they were in that round. The last line takes the best
# 1-thread and the best 2-thread rate over all rounds (the usual best-of-N against a host's
# interference; the medians keep it).
# Usage: bench/thread_scaling.sh [ROUNDS [BINDIR]]   (BINDIR default build/bin, after cmake --build
# build; another build's bin/ to compare engines on the same machine state)
set -euo pipefail
cd "$(dirname "$0")/.."
ROUNDS=${1:-10}
B=${2:-build/bin}
md() { "$@" --grains 4000 --steps 3000 --cache build/bench-packing-4000.state 2>/dev/null |
         sed -n 's/.*"particle_steps_per_s": \([0-9.e+]*\).*/\1/p'; }
for r in $(seq 1 "$ROUNDS"); do
  line=$("$B/core_probe")
  probe=$(echo "$line" | sed -n 's/.*"speedup": \([0-9.]*\).*/\1/p')
  stream=$(echo "$line" | sed -n 's/.*"stream_speedup": \([0-9.]*\).*/\1/p')
  trip=$(echo "$line" | sed -n 's/.*"roundtrip_ns": \([0-9.]*\).*/\1/p')
  synced=$(echo "$line" | sed -n 's/.*"synced_fma_speedup": \([0-9.]*\).*/\1/p')
  c0=$(md taskset -c 0 "$B/md_throughput" --only-threads 1)
  c1=$(md taskset -c 1 "$B/md_throughput" --only-threads 1)
  bound=$(OMP_PROC_BIND=true OMP_PLACES=cores md "$B/md_throughput" --only-threads 2)
  free=$(md "$B/md_throughput" --only-threads 2)
  echo "$r $probe $stream $c0 $c1 $bound $free ${trip:-0} ${synced:-0}"
done | awk '
  function median(a, n,   i, j, t) { for (i = 1; i <= n; i++) for (j = i + 1; j <= n; j++) if (a[j] < a[i]) { t = a[i]; a[i] = a[j]; a[j] = t }
                                    return n % 2 ? a[(n + 1) / 2] : (a[n / 2] + a[n / 2 + 1]) / 2 }
  { best = $4 > $5 ? $4 : $5
    printf "round %d: core_probe fma %.2f stream %.2f synced fma %.2f round trip %.0f ns | 1 thread vCPU0 %.3e vCPU1 %.3e (ceiling %.2f) | 2 threads bound %.3e: %.2f, unbound %.3e: %.2f\n",
           $1, $2, $3, $9, $8, $4, $5, ($4 + $5) / best, $6, $6 / best, $7, $7 / best
    fma[NR] = $2; st[NR] = $3; ceil[NR] = ($4 + $5) / best; sb[NR] = $6 / best; sf[NR] = $7 / best; one[NR] = best; two[NR] = $6
    if (best > top1) top1 = best; if ($6 > top2) top2 = $6; if ($7 > top2) top2 = $7 }
  END { n = NR
        printf "medians over %d rounds: core_probe fma %.2f stream %.2f; faster 1-thread %.3e; 2 threads bound %.3e; ceiling %.2f; speed-up bound %.2f, unbound %.2f\n",
               n, median(fma, n), median(st, n), median(one, n), median(two, n), median(ceil, n), median(sb, n), median(sf, n)
        printf "best of the %d rounds (what the code does when the host lets it): 1 thread %.3e, 2 threads %.3e, speed-up %.2f\n", n, top1, top2, top2 / top1 }'
