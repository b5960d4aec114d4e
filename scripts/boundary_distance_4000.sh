#!/bin/bash
# Distance from the boundary of the admissible set on N = 4000 states (docs/indeterminacy.md):
# pruned (exact minimum) runs, one at a time, OMP_NUM_THREADS=1.
# Usage: scripts/boundary_distance_4000.sh [QUASIGRAN] [STATES_DIR] [NAME...]
set -euo pipefail
cd "$(dirname "$0")/.."
QG=${1:-build/bin/quasigran}
DIR=${2:-/work/main/results/states-4000}
shift 2 || true
NAMES=${*:-A-1-100000 C-1-100000}
OUT=results/distance-4000
mkdir -p "$OUT"
export OMP_NUM_THREADS=1
for n in $NAMES; do
  [ -f "$OUT/$n.json" ] && continue
  echo "== $n"
  /usr/bin/time -f "%e s wall, %M kB" "$QG" indeterminacy "$DIR/$n.state" --json > "$OUT/$n.json.tmp" 2> "$OUT/$n.err"
  mv "$OUT/$n.json.tmp" "$OUT/$n.json"
  tail -1 "$OUT/$n.err"
done
