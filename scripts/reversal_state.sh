#!/usr/bin/env bash
# SPEC §7 check 4 (issue 5): reruns the run of data/scenes/paper/reversal-c.toml (C-1-100000,
# N = 4000, I = 1e-5, zeta 0.7, mu 0.3, reversal at eps_a = 2e-3) with `triax` directly, saving the
# state at the reversal and a copy relaxed at fixed axial strain, then `moduli` on that copy
# (and on the raw snapshot, which it refuses: not in equilibrium). scripts/reproduction.py reads
# the results for section 4 of docs/reproduction.md. ~4 min on one free core (15 min when shared).
# Usage: scripts/reversal_state.sh [STATES_DIR]   (default results/states-4000)
set -euo pipefail
cd "$(dirname "$0")/.."
states=${1:-results/states-4000}
export OMP_NUM_THREADS=${OMP_NUM_THREADS:-1}
run=results/paper/reversal-c/runs/C-1-100000-I1e-05-zeta0.7
mkdir -p "$(dirname "$run")"
build/bin/quasigran triax "$states/C-1-100000.state" --inertia 1e-5 --zeta 0.7 --mu 0.3 --strain-max 4e-3 \
  --reverse-at 2e-3 --out "$run.csv" --state-at-reversal "$run-reversal" --relax-saved-states 300000
build/bin/quasigran moduli "$run-reversal-1.relaxed.state" --json > "$run-reversal-1.relaxed.moduli.json"
build/bin/quasigran moduli "$run-reversal-1.state" --json > /dev/null 2> "$run-reversal-1.moduli.log" || true
cat "$run-reversal-1.moduli.log"
# The study's index: scripts/reproduction.py reads the run's summary there. This run replaces the
# scene's (same file names), so its summary replaces the scene's; created if the scene never ran.
idx=results/paper/reversal-c/index.json
/usr/bin/python3 - "$idx" "$run" <<'PY'
import json, os, sys
idx, run = sys.argv[1], sys.argv[2]
name = os.path.basename(run)
s = json.load(open(run + ".summary.json"))
entry = {"name": name, "csv": f"runs/{name}.csv", "protocol": "C", "seed": 1, "pressure": 1e5,
         "inertia": 1e-5, "zeta": 0.7, "ncc": False, "summary": s}
j = json.load(open(idx)) if os.path.exists(idx) else {
    "title": "C_load_reversal", "scene": "data/scenes/paper/reversal-c.toml", "plot_rescaled": False,
    "plot_strain_max": 0.004, "runs": []}
runs = [r for r in j["runs"] if r["name"] == name]
if runs:
    runs[0]["summary"].update(s)
else:
    j["runs"].append(entry)
json.dump(j, open(idx + ".tmp", "w"), indent=2)
os.replace(idx + ".tmp", idx)
PY
scripts/plot_study.py "$idx"
