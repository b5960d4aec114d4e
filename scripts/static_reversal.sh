#!/bin/bash
# Static load reversal on C-1-100000: loaded to q/P = 0.25 (state saved, its moduli), and the same
# path unloaded there to q = 0 and reloaded. 500 grains and 4000 grains.
cd /work/main
Q=${Q:-build/bin/quasigran}
export OMP_NUM_THREADS=1
for s in data/states/C-1-100000.state results/states-4000/C-1-100000.state; do
  n=$(basename $(dirname $s)); o=results/static-reversal/$n
  $Q static $s --q-max 0.25 --dq 0.025 --out $o-load.csv --state-out $o-0.25.state > $o-load.log 2>&1
  $Q moduli $o-0.25.state --diagonal --json > $o-0.25.moduli.json
  $Q static $s --q-max 0.3 --dq 0.025 --unload-at 0.25 --out $o-reversal.csv > $o-reversal.log 2>&1
done
