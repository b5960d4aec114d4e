#!/usr/bin/env bash
# Runs the static-vs-MD scene in a scratch directory and checks the agreement it reports:
# E_m within 2% of MD's initial slope, q/P within 0.01 along the static path.
set -euo pipefail
quasigran=$1 root=$2 work=$3
rm -rf "$work" && mkdir -p "$work" && cd "$work"
ln -s "$root/data" data
"$quasigran" run "$root/tests/scenes/static_vs_md_small.toml"
/usr/bin/python3 - <<'PY'
import json, sys
r = json.load(open("static-vs-md-small/static_vs_md.json"))
ok = abs(r["E_m_over_md_initial_slope"] - 1) < 0.02 and r["max_abs_q_over_P_difference"] < 0.01 \
    and r["static"]["end"] == "reached q-max"
print(json.dumps(r, indent=1))
sys.exit(0 if ok else 1)
PY
