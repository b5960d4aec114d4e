#!/bin/bash
# The static path's cost against N (issue 15): a 500-grain state replicated 2, 4 and 8 times per
# axis (4000, 32 000, 256 000 grains: the same periodic packing, the same path), each replica also
# dilated into a gas and recompressed by MD (a new network of the same density), and the path
# `static --dq 0.1` to q/P 0.8 (256 000 grains: 0.4) with each preconditioner that fits.
#
#     scripts/static_scaling_ladder.sh OUT [STATE] [BINARY]
#
# STATE: default data/states/A-1-100000.state. BINARY: default build/bin/quasigran (copy it first
# if you rebuild while this runs). One thread per run, one run at a time; OUT/ladder.txt gets
# "TAG rc=RC USER SYSTEM WALL MAXRSS_KB" per run, OUT/TAG.json the path's summary (its
# `preconditioner`, `factor_nonzeros`, counts and timers). CHOLMOD is not tried at 256 000
# grains: its predicted factor (5.4e9 entries, 43 GB) is refused at once (docs/static-solver.md,
# "Which preconditioner"). About 25 min on one core of the 2-core machine. The runs of
# docs/log/2026-12-22-preconditioner-ladder.md were these commands typed by hand.
set -euo pipefail
OUT=${1:?usage: static_scaling_ladder.sh OUT [STATE] [BINARY]}
ROOT=$(cd "$(dirname "$0")/.." && pwd)
STATE=$(realpath "${2:-$ROOT/data/states/A-1-100000.state}")
QG=$(realpath "${3:-$ROOT/build/bin/quasigran}")
export OMP_NUM_THREADS=1 OPENBLAS_NUM_THREADS=1 PYTHONPATH=$ROOT/build/python
mkdir -p "$OUT" && cd "$OUT"

run() {  # STATE QMAX PRECONDITIONER TAG
  local rc=0
  /usr/bin/time -f "%U %S %e %M" -o "$4.time" "$QG" static "$1" --q-max "$2" --dq 0.1 \
    --preconditioner "$3" --out "$4.csv" > "$4.log" 2>&1 || rc=$?
  echo "$4 rc=$rc $(cat "$4.time" | tail -1)" >> ladder.txt
}

for t in 2:4000 4:32000 8:256000; do
  k=${t%:*} n=${t#*:}
  [ -f "rep-$n.state" ] || /usr/bin/python3 "$ROOT/scripts/replicate_state.py" "$STATE" "rep-$n.state" --times "$k,$k,$k"
  if [ ! -f "fresh-$n.state" ]; then
    /usr/bin/python3 "$ROOT/scripts/dilate_state.py" "rep-$n.state" "gas-$n.state"
    "$QG" compress "gas-$n.state" --pressure 1e5 --mu 0.3 --zeta 0.7 --control-inertia 1e-2 \
      --out "fresh-$n.state" > "fresh-$n.log" 2>&1
  fi
done
for kind in rep fresh; do
  run "$kind-4000.state" 0.8 cholmod "$kind-4000-cholmod"
  run "$kind-4000.state" 0.8 amg "$kind-4000-amg"
  run "$kind-4000.state" 0.4 amg "$kind-4000-amg-0.4"
  run "$kind-32000.state" 0.8 amg "$kind-32000-amg"
  run "$kind-32000.state" 0.4 amg "$kind-32000-amg-0.4"
  run "$kind-32000.state" 0.8 cholmod "$kind-32000-cholmod"
  run "$kind-256000.state" 0.4 auto "$kind-256000-auto"
done
cat ladder.txt
