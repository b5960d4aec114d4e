#!/bin/bash
# The 32 000-grain point of issue 5's cost scaling (500 -> 4000 -> 32 000 grains): the 4000-grain
# A-1-100000 state replicated 2x2x2 (scripts/replicate_state.py: the same periodic packing, so the
# same path), static solver at dq 0.2 (0.5% error at 4000 grains) and MD NCC at I = 3e-5 (0.5%),
# one thread each, one after the other; CPU seconds from /usr/bin/time, and the error of each
# path against the 4000-grain reference (static dq 0.05 of bench/static_vs_md_speed.py).
# Usage: bench/scaling_32000.sh [QUASIGRAN]   (results in results/scaling/)
set -euo pipefail
cd "$(dirname "$0")/.."
QG=${1:-build/bin/quasigran}
OUT=results/scaling
REF=${REF:-results/speed/A-4000-100000/runs/static-dq0.05.csv}
mkdir -p "$OUT"
export OMP_NUM_THREADS=1
S=$OUT/A-1-100000-x8.state
[ -f "$S" ] || PYTHONPATH=build/python /usr/bin/python3 scripts/replicate_state.py results/states-4000/A-1-100000.state "$S" --times 2,2,2
if [ ! -f "$OUT/static-dq0.2.json" ]; then
  /usr/bin/time -f "%U %S %e" -o "$OUT/static-dq0.2.time" "$QG" static "$S" --q-max 0.8 --dq 0.2 \
    --out "$OUT/static-dq0.2.csv" > "$OUT/static-dq0.2.log" 2>&1 || true
fi
if [ ! -f "$OUT/md-I3e-05.summary.json" ]; then
  e_top=$(awk -F, 'NR > 1 && $3 <= 0.8 + 1e-9 { e = $1 } END { print e }' "$REF")
  /usr/bin/time -f "%U %S %e" -o "$OUT/md-I3e-05.time" "$QG" triax "$S" --ncc --inertia 3e-5 --zeta 0.7 \
    --strain-max "$(python3 -c "print(1.3 * $e_top)")" --record-strain "$(python3 -c "print($e_top / 400)")" \
    --out "$OUT/md-I3e-05.csv" > "$OUT/md-I3e-05.log" 2>&1 || true
fi
python3 - "$REF" "$OUT" <<'EOF'
import csv, sys
ref, out = sys.argv[1], sys.argv[2]
def curve(p):
    r = list(csv.DictReader(open(p)))
    return [(float(x["q_over_P"]), float(x["eps_a"])) for x in r]
def eps_at(c, q):
    # first crossing of q, linear in between (MD's q is noisy: first crossing, as the bench script)
    for (q0, e0), (q1, e1) in zip(c, c[1:]):
        if q0 < q <= q1 + 1e-6 and q1 > q0:
            return e0 + (q - q0) / (q1 - q0) * (e1 - e0)
    return float("nan")
r = curve(ref)
checks = [0.2, 0.4, 0.6, 0.8]
for name in ("static-dq0.2", "md-I3e-05"):
    t = open(f"{out}/{name}.time").read().split()
    c = curve(f"{out}/{name}.csv")
    err = max(abs(eps_at(c, q) / eps_at(r, q) - 1) for q in checks)
    print(f"{name}: CPU {float(t[0]) + float(t[1]):.1f} s (wall {float(t[2]):.1f} s), "
          f"max relative eps_a error at q/P 0.2..0.8 against the 4000-grain reference {err:.2e}")
EOF
