#!/usr/bin/env bash
# Reproduces the table of docs/triaxial.md: the lateral stress control's bandwidth against the
# result, on the shipped 500-grain A state at 100 kPa (axial strain 2e-3). Prints, per I and
# bandwidth, the largest |sigma_2/P - 1|, eps_a where q/P first exceeds 0.5, and the initial
# tangent modulus of the summary (docs/triaxial.md).
#   bench/triax_control_bandwidth.sh [build/bin/quasigran]
set -euo pipefail
qg=${1:-build/bin/quasigran}
root=$(cd "$(dirname "$0")/.." && pwd)
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
echo "| I | bandwidth | max lateral error | eps_a at q/P = 0.5 | initial tangent (MPa) |"
echo "|---|---|---|---|---|"
for I in 1e-3 1e-4 1e-5; do
  for b in 0.2 1 3 6 10; do
    OMP_NUM_THREADS=1 "$qg" triax "$root/data/states/A-1-100000.state" --inertia "$I" --strain-max 2e-3 \
      --control-bandwidth "$b" --out "$work/t.csv" 2>/dev/null
    /usr/bin/python3 - "$work/t.csv" "$I" "$b" <<'PY'
import csv, json, sys
r = list(csv.DictReader(open(sys.argv[1])))
lat = max(abs(float(x["sigma_2"]) / 1e5 - 1) for x in r)
e = next(float(x["eps_a"]) for x in r if float(x["q_over_P"]) > 0.5)
E0 = json.load(open(sys.argv[1][:-4] + ".summary.json"))["initial_tangent_modulus"]
print(f"| {sys.argv[2]} | {sys.argv[3]} | {lat:.4f} | {e:.4g} | {E0 / 1e6:.1f} |")
PY
  done
done
