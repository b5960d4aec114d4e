"""A Python scene that uses the module (`quasigran run tests/scenes/moduli_scene.py`, test
cli.scene_python_module): the moduli of the shipped 500-grain A state at 100 kPa must be those
the CLI's `moduli` gives (E_m 481.40 MPa, docs/python.md). Exits 0 when they are, 5 when not,
so that the caller sees the module ran under `run` and its verdict came back."""
import os
import sys

import quasigran as qg

data = os.environ.get("QG_DATA_DIR", os.path.join(os.path.dirname(__file__), "..", "..", "data"))
m = qg.moduli(os.path.join(data, "states", "A-1-100000.state"), diagonal=True)
print(f"E_m {m.E_m / 1e6:.2f} MPa")
sys.exit(0 if abs(m.E_m / 481.40e6 - 1) < 1e-4 else 5)
