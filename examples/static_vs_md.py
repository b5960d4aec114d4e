#!/usr/bin/env python3
"""The default scene (data/scenes/default.toml) in Python: the static solver's path of a fixed
contact network beside the MD triaxial test with no contact creation (NCC) from the same shipped
500-grain state at 100 kPa; q/P to 0.8 in steps of 0.05, I = 1e-5, zeta = 0.7. Prints E_m against
MD's initial slope and the largest q/P difference; writes results/default-py/. From the repository
root:  PYTHONPATH=build/python OMP_NUM_THREADS=1 python3 examples/static_vs_md.py
"""
import pathlib
import matplotlib; matplotlib.use("Agg")  # noqa: E702
import matplotlib.pyplot as plt
import numpy as np
import quasigran as qg

root = pathlib.Path(__file__).resolve().parents[1]
out = root / "results" / "default-py"
out.mkdir(parents=True, exist_ok=True)
state = qg.read_state(root / "data" / "states" / "A-1-100000.state")
st = qg.static_path(state, q_max=0.8, dq=0.05, out=out / "static.csv").records
md = qg.triax(state, ncc=True, inertia=1e-5, zeta=0.7, strain_max=1.05 * st["eps_a"][-1], out=out / "md_ncc.csv")
E_m, E_md = qg.moduli(state, diagonal=True).E_m, md["initial_tangent_modulus"]
diff = np.abs(np.interp(st["eps_a"], md.records["eps_a"], md.records["q_over_P"]) - st["q_over_P"])
print(f"static: q/P {st['q_over_P'][-1]:.3f} at eps_a {st['eps_a'][-1]:.4g}; MD NCC: {md['steps']} steps")
print(f"E_m {E_m / 1e6:.5g} MPa (moduli) vs {E_md / 1e6:.5g} MPa (MD initial slope): ratio {E_m / E_md:.4f}")
print(f"max |q/P static - q/P MD| = {diff.max():.4f} (at q/P = {st['q_over_P'][diff.argmax()]:.3f})")
fig, ax = plt.subplots(1, 2, figsize=(10, 4))
for a, y in zip(ax, ("q_over_P", "eps_v")):
    a.plot(md.records["eps_a"], md.records[y], "-", lw=1, label="MD, NCC")
    a.plot(st["eps_a"], st[y], "o", ms=4, label="static solver")
    a.set(xlabel="eps_a", ylabel=y), a.legend(), a.grid(alpha=0.3)
fig.tight_layout()
fig.savefig(out / "static_vs_md.png", dpi=120)
