#!/usr/bin/python3
"""The unloading after a load reversal against E_m of the state at the reversal (issues 4 and 5):
q/P at the reversal, E_m, the stiffest local tangent past a q drop of 0.005 P, the q-drop intervals
where the local tangent and the secant stay within 5% of E_m, the secant at drops of 0.05, 0.1 and
0.2 P, the recovered strain at q = 0 over q_rev/E_m; with an MD run's summary beside it, also the
summary's 0.01-0.05 P slope.

    scripts/reversal_profile.py RUN.csv MODULI.json

RUN.csv: a `triax` CSV (its `branch` column marks the unloading) or a `static --unload-at` CSV (the
first fall of q/P); MODULI.json: `quasigran moduli STATE --json` of the state at the reversal.
The same measures as section 4 of docs/reproduction.md (both use scripts/unloading.py)."""
import csv
import json
import os
import sys

from unloading import reversal_branch, unloading_profile, within

if len(sys.argv) != 3:
    sys.exit(__doc__)
rows = list(csv.DictReader(open(sys.argv[1])))
d = {k: [float(r[k]) for r in rows] for k in rows[0]}
E = json.load(open(sys.argv[2]))["exact"]["E_m"]
summary_path = sys.argv[1][: -len(".csv")] + ".summary.json"
summ = json.load(open(summary_path)) if os.path.exists(summary_path) else None
P = summ["pressure"] if summ else 0.5 * (d["sigma_2"][0] + d["sigma_3"][0])
prof = unloading_profile(d, P, E)
k0, branch = reversal_branch(d)
q0 = d["q_over_P"][k0]


def at(x, key):
    return min(prof, key=lambda p: abs(p["dq"] - x))[key]


tangents = [p for p in prof if p["tangent"] == p["tangent"] and p["dq"] >= 0.005]
stiff = max(tangents, key=lambda p: p["tangent"]) if tangents else None
tan, sec = within(prof, "tangent"), within(prof, "secant")
fmt = lambda iv: f"{iv[0]:.3g}-{iv[1]:.3g} P" if iv else "none"  # noqa: E731
line = f"q/P at reversal {q0:.4f}  E_m {E / 1e6:.4g} MPa"
if summ and summ.get("reversals"):
    line += f"  slope(0.01-0.05 P) / E_m {summ['reversals'][0]['tangent_modulus'] / E:.3f}"
if stiff:
    line += f"  stiffest tangent / E_m {stiff['tangent']:.3f} (at {stiff['dq']:.3g} P)"
print(line)
print(f"first drop {prof[0]['dq']:.3g} P: secant {prof[0]['secant']:.3f} E_m  tangent within 5%: {fmt(tan)}  "
      f"secant within 5%: {fmt(sec)}  secant at 0.05 / 0.1 / 0.2 P: {at(0.05, 'secant'):.3f} / "
      f"{at(0.1, 'secant'):.3f} / {at(0.2, 'secant'):.3f} E_m")
e_end = d["eps_a"][branch[-1]]
line = (f"eps_a at the end of the unloading (q/P {d['q_over_P'][branch[-1]]:.3g}): {e_end:.4g}  "
        f"recovered / (q_rev/E_m): {(d['eps_a'][k0] - e_end) / (q0 * P / E):.2f}")
if "sliding_fraction" in d:
    line += f"  lowest sliding fraction {min(p['sliding'] for p in prof):.3f}"
print(line)
