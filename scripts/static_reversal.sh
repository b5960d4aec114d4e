#!/bin/bash
# Load reversal on C-1-100000 at q/P = 0.25, early in the curve (SPEC §7 check 4; the paper's
# figure reverses "at different points"): the static path loaded to q/P = 0.25 (state saved, its
# moduli), the same path unloaded there to q = 0 and reloaded; for 500 grains also MD from the
# same state reversed at the static eps_a of q/P = 0.25 (1.31e-4), full run and NCC.
# Usage: scripts/static_reversal.sh   (Q=path/to/quasigran to use another binary)
set -e
cd "$(dirname "$0")/.."
Q=${Q:-build/bin/quasigran}
export OMP_NUM_THREADS=1
mkdir -p results/static-reversal
for s in data/states/C-1-100000.state results/states-4000/C-1-100000.state; do
  [ -f "$s" ] || continue
  n=$(basename "$(dirname "$s")"); o=results/static-reversal/$n
  $Q static "$s" --q-max 0.25 --dq 0.025 --out "$o-load.csv" --state-out "$o-0.25.state" > "$o-load.log" 2>&1 || true
  $Q moduli "$o-0.25.state" --diagonal --json > "$o-0.25.moduli.json"
  $Q static "$s" --q-max 0.3 --dq 0.025 --unload-at 0.25 --out "$o-reversal.csv" > "$o-reversal.log" 2>&1 || true
done
s=data/states/C-1-100000.state
$Q triax $s --inertia 1e-5 --zeta 0.7 --reverse-at 1.31e-4 --strain-max 3e-4 --record-strain 5e-7 \
  --out results/static-reversal/md500-full-I1e-5.csv
for I in 1e-5 1e-6; do
  $Q triax $s --ncc --inertia $I --zeta 0.7 --reverse-at 1.31e-4 --strain-max 3e-4 --record-strain 5e-7 \
    --out results/static-reversal/md500-ncc-I$I.csv
done
# The measures docs/static-solver.md and docs/reproduction.md §4 quote, against E_m of the static
# state at q/P = 0.25.
m=results/static-reversal/states-0.25.moduli.json
for run in states-reversal md500-full-I1e-5 md500-ncc-I1e-5 md500-ncc-I1e-6; do
  echo "== $run"; scripts/reversal_profile.py results/static-reversal/$run.csv $m
done
