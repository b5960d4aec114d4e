#!/usr/bin/env python3
"""Force indeterminacy along an MD path: a triaxial test (I = 1e-4, zeta = 0.7) from the shipped
500-grain protocol C state at 100 kPa saves its states at a few axial strains; `indeterminacy`
then gives, for the initial and each saved state, the degree of force indeterminacy h per degree of
freedom and the mechanisms k of its contact network (sliding contacts as constraints). Writes
results/indeterminacy-path-py/. From the repository root:
    PYTHONPATH=build/python OMP_NUM_THREADS=1 python3 examples/indeterminacy_path.py
"""
import csv
import pathlib
import quasigran as qg

root = pathlib.Path(__file__).resolve().parents[1]
out = root / "results" / "indeterminacy-path-py"
out.mkdir(parents=True, exist_ok=True)
start = root / "data" / "states" / "C-1-100000.state"
md = qg.triax(start, inertia=1e-4, zeta=0.7, strain_max=2.1e-3, save_states_at=[1e-4, 5e-4, 1e-3, 2e-3],
              save_states_prefix=out / "path", out=out / "triax.csv")
with open(out / "path.index.csv") as f:
    saved = [(float(row["eps_a"]), float(row["q_over_P"]), out / pathlib.Path(row["file"]).name) for row in csv.DictReader(f)]
points = [(0.0, 0.0, start)] + saved
h = qg.indeterminacy([p for _, _, p in points]).records
print(f"MD: {md['steps']} steps, peak q/P {md.peak:.3f}; {len(saved)} states saved")
print(" eps_a     q/P     z*     h/DOF    k")
for (e, q, _), zs, hd, k in zip(points, h["z_star"], h["h_per_dof"], h["k"]):
    print(f"{e:7.1e}  {q:6.3f}  {zs:5.3f}  {hd:7.4f}  {int(k):4d}")
