#!/usr/bin/python3
"""The unloading after a load reversal against E_m of the state at the reversal (issue 5,
docs/triaxial.md): q/P at the reversal, E_m, the 0.01-0.05 P slope (summary), the stiffest local
tangent past a q drop of 0.005 P, the q-drop intervals where the local tangent and the secant
stay within 5% of E_m, the secant at a drop of 0.2 P, the recovered strain at q = 0 over q_rev/E_m.

    scripts/reversal_profile.py RUN.csv MODULI.json     # RUN.summary.json read beside RUN.csv

The same measures as section 4 of docs/reproduction.md (scripts/reproduction.py)."""
import csv
import json
import statistics as st
import sys

if len(sys.argv) != 3:
    sys.exit(__doc__)
rows = list(csv.DictReader(open(sys.argv[1])))
d = {k: [float(r[k]) for r in rows] for k in rows[0]}
summ = json.load(open(sys.argv[1][: -len(".csv")] + ".summary.json"))
E = json.load(open(sys.argv[2]))["exact"]["E_m"]
P = summ["pressure"]
b = d["branch"]
k0 = b.index(1)
e0, q0 = d["eps_a"][k0], d["q_over_P"][k0]
pts = [(e0 - d["eps_a"][k], q0 - d["q_over_P"][k], d["sliding_fraction"][k])
       for k in range(k0 + 1, len(b)) if b[k] == 1 and e0 - d["eps_a"][k] > 0]
prof = []
for de, dq, sl in pts:
    w = [(x, y) for x, y, _ in pts if de / 1.25 <= x <= de * 1.25]
    tan = float("nan")
    if len(w) >= 3:
        mx, my = st.mean(x for x, _ in w), st.mean(y for _, y in w)
        sxx = sum((x - mx) ** 2 for x, _ in w)
        tan = sum((x - mx) * (y - my) for x, y in w) / sxx * P / E if sxx > 0 else tan
    prof.append({"dq": dq, "secant": dq * P / de / E, "tangent": tan, "sliding": sl})


def within(key):
    best = cur = None
    for p in prof:
        if abs(p[key] - 1) <= 0.05:
            cur = (cur[0], p["dq"]) if cur else (p["dq"], p["dq"])
            if not best or cur[1] - cur[0] > best[1] - best[0]:
                best = cur
        else:
            cur = None
    return best


def at(x, key):
    return min(prof, key=lambda p: abs(p["dq"] - x))[key]


stiff = max((p for p in prof if p["tangent"] == p["tangent"] and p["dq"] >= 0.005), key=lambda p: p["tangent"])
slope = summ["reversals"][0]["tangent_modulus"]
tan, sec = within("tangent"), within("secant")
fmt = lambda iv: f"{iv[0]:.3g}-{iv[1]:.3g} P" if iv else "none"  # noqa: E731
print(f"q/P at reversal {q0:.4f}  E_m {E / 1e6:.4g} MPa  slope(0.01-0.05 P) / E_m {slope / E:.3f}  "
      f"stiffest tangent / E_m {stiff['tangent']:.3f} (at {stiff['dq']:.3g} P)")
print(f"tangent within 5%: {fmt(tan)}  secant within 5%: {fmt(sec)}  secant at 0.2 P: {at(0.2, 'secant'):.3f} E_m  "
      f"secant at 0.002 P: {at(0.002, 'secant'):.3f} E_m")
print(f"eps_a at q = 0: {d['eps_a'][-1]:.4g}  recovered / (q_rev/E_m): {(e0 - d['eps_a'][-1]) / (q0 * P / E):.2f}  "
      f"lowest sliding fraction {min(p['sliding'] for p in prof):.3f}")
