#!/usr/bin/env bash
# polydisperse_e2e.sh QUASIGRAN ROOT DIR: a bidisperse gas prepared by protocol A (100 grains,
# 100 kPa) end to end: the state records its distribution and is in equilibrium by the saved
# contacts; its contact list is the geometric one (the LAMMPS copy recomputes contacts from the
# overlaps). Then the static solver against MD NCC on the shipped 500-grain polydisperse A state
# (uniform 0.7-1.3 mm, 100 kPa; made by the same command at 500 grains, docs/polydisperse.md):
# moduli's E_m within 2% of MD's initial slope, q/P within 0.01 up to q/P = 0.3. (Not on the
# 100-grain state: MD's lateral stress control oscillates in cells that small, equal spheres
# alike, docs/polydisperse.md.)
set -euo pipefail
qg=$1; root=$2; dir=$3
rm -rf "$dir" && mkdir -p "$dir" && cd "$dir"
spec=bidisperse:0.7e-3:1.4e-3:0.5
"$qg" prepare --protocol A --grains 100 --seeds 2 --pressures 100e3 --size-distribution $spec --out states 2>/dev/null
"$qg" info states/A-2-100000.state --json > state.json
"$qg" convert states/A-2-100000.state copy.data
"$qg" info copy.data --json > copy.json
cat > cmp.toml <<SCENE
job   = "static_vs_md"
state = "$root/data/states/poly/A-uniform-1-100000.state"
out   = "cmp"
[static]
q_max = 0.3
dq    = 0.1
[md]
inertia = 1e-5
SCENE
"$qg" run cmp.toml > /dev/null
/usr/bin/python3 - <<'PY'
import json, sys
s, c, r = (json.load(open(p)) for p in ("state.json", "copy.json", "cmp/static_vs_md.json"))
checks = {
  "distribution recorded": s["sizes"]["distribution"] == "bidisperse:0.0007:0.0014:0.5",
  "LAMMPS copy keeps it": c["sizes"]["distribution"] == s["sizes"]["distribution"],
  "two classes of 50": [k["grains"] for k in s["coordination"]["size_classes"]] == [50, 50],
  "d_min, d_max": (s["sizes"]["d_min"], s["sizes"]["d_max"]) == (0.0007, 0.0014),
  "equilibrium by the saved contacts": s["residuals"]["max_force_over_a2P"] < 1e-4
      and s["residuals"]["max_torque_over_a3P"] < 1e-4,
  "pressure": abs(s["pressure"] / 1e5 - 1) < 1e-3,
  "MD contacts = geometric overlaps": c["contacts"]["count"] == s["contacts"]["count"],
  "E_m vs MD initial slope within 2%": abs(r["E_m_over_md_initial_slope"] - 1) < 0.02,
  "q/P within 0.01": r["max_abs_q_over_P_difference"] < 0.01,
  "static path reached q-max": r["static"]["end"] == "reached q-max",
}
for k, v in checks.items(): print(("ok   " if v else "FAIL ") + k)
print(json.dumps({"E_m_over_md_initial_slope": r["E_m_over_md_initial_slope"],
                  "max_abs_q_over_P_difference": r["max_abs_q_over_P_difference"]}))
sys.exit(0 if all(checks.values()) else 1)
PY
