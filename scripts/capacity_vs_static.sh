#!/bin/bash
# Rigid-limit capacity (quasigran capacity) against the static solver's end of regime I
# (quasigran static, stress-controlled triaxial path to "no equilibrium") for the 500-grain A
# states, and two stiffer ones (kappa up): A-1-10000 decompressed with mu = 0 (protocol A's
# assembly friction) to 1 kPa and 100 Pa. One job at a time, OMP_NUM_THREADS=1. Finished runs are
# kept (delete results/capacity_vs_static/ to redo). Then the table and the figure:
#   scripts/capacity_vs_static.py results/capacity_vs_static  (markdown table, capacity_vs_static.png)
# Usage: [OUT=DIR] scripts/capacity_vs_static.sh [QUASIGRAN]    (default build/bin/quasigran, DIR results/capacity_vs_static)
# The static end is the path's peak q/P (q_over_P_peak: the limit load, strain increments taking over
# where stress increments fail).
# docs/indeterminacy.md, "Capacity against the static solver's end of regime I", has the numbers.
set -euo pipefail
cd "$(dirname "$0")/.."
QG=${1:-build/bin/quasigran}
OUT=${OUT:-results/capacity_vs_static}
mkdir -p "$OUT"
export OMP_NUM_THREADS=1
DQ=${DQ:-0.02}
QMAX=${QMAX:-2.5}

# Stiffer states: decompress A-1-10000 (mu = 0 and zeta = 0.7 during the decompression, as
# protocol A's assembly; the written state carries mu = 0.3 and ft = 0, as A-1-10000 itself;
# without --zeta the state's own zeta = 0 never settles: 2e6 undamped steps left |F| ~ 0.1 a^2 P).
lowp() {  # NAME PRESSURE FROM: 0 when the state exists
  local name=$1 p=$2 from=$3
  [ -f "$OUT/$name.state" ] && return 0
  [ -f "$from" ] || return 1
  echo "== compress $from -> $name ($p Pa)"
  /usr/bin/time -f "%e s" "$QG" compress "$from" --pressure "$p" --mu 0 --zeta 0.7 --max-steps 8000000 \
    --out "$OUT/$name.mu0.state" > "$OUT/$name.compress.log" 2>&1 \
    || { echo "compress to $p Pa did not finish (see $OUT/$name.compress.log)"; return 1; }
  # compress writes the material it compressed with (mu = 0); the test material is mu = 0.3, as
  # protocol A's states carry (quasigran prepare does the same).
  sed 's/^\(material .*\) mu 0 /\1 mu 0.29999999999999999 /' "$OUT/$name.mu0.state" > "$OUT/$name.state"
  grep -q '^material .* mu 0.29999999999999999 ' "$OUT/$name.state" || { echo "could not set mu = 0.3"; rm -f "$OUT/$name.state"; return 1; }
}

static_run() {  # STATE NAME
  local state=$1 name=$2
  [ -f "$OUT/$name.static.json" ] && return 0
  echo "== static $name (dq $DQ, q-max $QMAX)"
  /usr/bin/time -f "%e s" "$QG" static "$state" --path triaxial --q-max "$QMAX" --dq "$DQ" \
    --out "$OUT/$name.static.csv" > "$OUT/$name.static.log" 2>&1 || true   # exit 2: stopped before q-max
  tail -3 "$OUT/$name.static.log"
}

capacity_run() {  # STATE NAME
  local state=$1 name=$2
  [ -f "$OUT/$name.capacity.json" ] && return 0
  echo "== capacity $name"
  "$QG" capacity "$state" --json > "$OUT/$name.capacity.json.tmp" 2> "$OUT/$name.capacity.log" || true
  mv "$OUT/$name.capacity.json.tmp" "$OUT/$name.capacity.json"
}

for p in 1e+06 316000 100000 31600 10000; do
  static_run data/states/A-1-$p.state A-1-$p
done
# Stiffest first (the rigid-limit question), then the capacities of the shipped states, then 100 Pa.
have1k=0
if lowp A-1-1000 1000 data/states/A-1-10000.state; then
  have1k=1
  static_run "$OUT/A-1-1000.state" A-1-1000
  capacity_run "$OUT/A-1-1000.state" A-1-1000
fi
for p in 10000 31600 100000 316000 1e+06; do capacity_run data/states/A-1-$p.state A-1-$p; done
if [ "${SKIP_100:-0}" = 1 ]; then exit 0; fi
if [ $have1k = 1 ] && lowp A-1-100 100 "$OUT/A-1-1000.state"; then
  static_run "$OUT/A-1-100.state" A-1-100
  capacity_run "$OUT/A-1-100.state" A-1-100
fi
scripts/capacity_vs_static.py "$OUT" "$QG"
