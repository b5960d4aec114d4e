#!/usr/bin/python3
"""How far the grains of STATE moved from REFERENCE (same grains, e.g. a static path's
--state-out against its input), in mean diameters (shortest periodic image, the cell's
deformation included), and the pairs that overlap in STATE without being contacts of either
state: contacts the fixed network ignores (docs/static-solver.md). Reads the states with the
Python module without their input checks (quasigran.read_state(..., validate=False)): a state
whose grains overlap non-network neighbours deeply is refused by the checks.

    PYTHONPATH=build/python scripts/state_displacements.py STATE REFERENCE
"""
import sys

import numpy as np
import quasigran as qg


def load(path):
    s = qg.read_state(path, validate=False)
    c = s.contacts
    return np.array(s.cell.L), np.array(s.positions), np.array(s.radii), set(zip(c.i.tolist(), c.j.tolist()))


if len(sys.argv) != 3:
    sys.exit(__doc__)
L, x, r, C = load(sys.argv[1])
_, x0, _, C0 = load(sys.argv[2])
d = x - x0
d -= L * np.round(d / L)
moved = np.linalg.norm(d, axis=1) / (2 * r.mean())
top = np.argsort(-moved)[:5]
print(f"displacement / mean diameter: median {np.median(moved):.3g}, largest "
      + ", ".join(f"grain {k} {moved[k]:.3g}" for k in top))
overlaps = []
for a in range(len(x)):
    dd = x[a + 1:] - x[a]
    dd -= L * np.round(dd / L)
    h = r[a] + r[a + 1:] - np.linalg.norm(dd, axis=1)
    for b in np.where(h > 0)[0]:
        j = a + 1 + b
        if (a, j) not in C and (a, j) not in C0:
            overlaps.append(h[b] / min(r[a], r[j]))
overlaps = np.array(overlaps)
print(f"pairs overlapping outside both contact lists: {len(overlaps)}"
      + (f", deepest h/R {overlaps.max():.3g}, {int((overlaps > 0.05).sum())} deeper than 0.05 R" if len(overlaps) else ""))
