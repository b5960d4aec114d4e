#!/usr/bin/env python3
"""The elastic moduli along the shipped pressure ladder of protocol A (data/states/A-1-*.state):
pressure, stiffness level kappa, coordination z*, and the exact and affine (Voigt) Young, bulk and
shear moduli with the Poisson ratio. Run from the repository root:

    PYTHONPATH=build/python OMP_NUM_THREADS=1 python3 examples/moduli_ladder.py
"""
import pathlib
import sys

import quasigran as qg

root = pathlib.Path(__file__).resolve().parents[1]
states = sorted((root / "data" / "states").glob("A-1-*.state"), key=lambda p: qg.info(p).pressure)
if not states:
    sys.exit("no data/states/A-1-*.state")

print(f"{'P [kPa]':>8} {'kappa':>7} {'z*':>6} {'E_m [MPa]':>10} {'(Voigt)':>9} {'nu_m':>7} "
      f"{'B [MPa]':>8} {'(Voigt)':>9} {'G [MPa]':>8} {'(Voigt)':>9}")
for path in states:
    s = qg.read_state(path)
    d = qg.info(s)
    m = qg.moduli(s)
    print(f"{d.pressure / 1e3:8.1f} {d['kappa']:7.0f} {d.coordination['z_star']:6.3f} "
          f"{m.E_m / 1e6:10.2f} {m.E_m_voigt / 1e6:9.2f} {m.poisson:7.4f} "
          f"{m.bulk / 1e6:8.2f} {m.bulk_voigt / 1e6:9.2f} {m.shear / 1e6:8.2f} {m.shear_voigt / 1e6:9.2f}")
