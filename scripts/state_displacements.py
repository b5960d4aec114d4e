#!/usr/bin/python3
"""How far the grains of STATE moved from REFERENCE (same grains, e.g. a static path's
--state-out against its input), in mean diameters (shortest periodic image, the cell's
deformation included), and the pairs that overlap in STATE without being contacts of either
state: contacts the fixed network ignores (docs/static-solver.md). Reads the native text format
directly, without its input checks (a state whose grains overlap non-network neighbours deeply
is refused by quasigran itself).

    scripts/state_displacements.py STATE REFERENCE     (numpy)
"""
import sys

import numpy as np


def load(path):
    L, rows, contacts = None, [], set()
    with open(path) as f:
        for line in f:
            if line.startswith("cell "):
                L = np.array([float(v) for v in line.split()[1:4]])
            elif line.startswith("grains"):
                rows = [[float(v) for v in next(f).split()[:4]] for _ in range(int(line.split()[1]))]
            elif line.startswith("contacts"):
                for _ in range(int(line.split()[1])):
                    t = next(f).split()
                    contacts.add((int(t[0]), int(t[1])))
    return L, np.array(rows), contacts


if len(sys.argv) != 3:
    sys.exit(__doc__)
L, X, C = load(sys.argv[1])
_, X0, C0 = load(sys.argv[2])
x, r = X[:, :3], X[:, 3]
d = x - X0[:, :3]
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
