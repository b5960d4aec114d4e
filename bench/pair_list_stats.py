#!/usr/bin/python3
"""What the MD pair list of a packing looks like to the 2-thread step and to the SIMD pair loop
(docs/benchmarks.md, docs/md-engine.md): the Verlet pairs (cutoff 2 R_max + 0.1 mean diameter,
the engine's skin), those touching, how many pairs join grains of the two halves of the grain
index range (what a 2-thread split in index order passes between the cores) and how many grains
are in such a pair, and how many 8-pair SIMD batches hold a touching pair with the list in (i, j)
order and with the touching pairs first in each 256-pair block (PairList::group_touching_first).

    bench/pair_list_stats.py STATE      (e.g. build/bench-packing-4000.state; numpy)
"""
import sys

import numpy as np

if len(sys.argv) != 2:
    sys.exit(__doc__)
L = None
rows = []
with open(sys.argv[1]) as f:
    for line in f:
        if line.startswith("cell "):
            L = np.array([float(v) for v in line.split()[1:4]])
        if line.startswith("grains"):
            for _ in range(int(line.split()[1])):
                rows.append([float(v) for v in next(f).split()[:4]])
            break
X = np.array(rows)
x, r = X[:, :3], X[:, 3]
n = len(x)
cutoff = 2 * r.max() + 0.1 * 2 * r.mean()
pairs = []  # (i, j, touching), sorted by (i, j)
for a in range(n):
    d = x[a + 1:] - x[a]
    d -= L * np.round(d / L)
    d2 = np.einsum("ij,ij->i", d, d)
    for b in np.where(d2 < cutoff * cutoff)[0]:
        j = a + 1 + b
        pairs.append((a, j, d2[b] < (r[a] + r[j]) ** 2))
touching = np.array([p[2] for p in pairs])
m = len(pairs)
half = n // 2
cross = [(i, j) for i, j, _ in pairs if (i < half) != (j < half)]
grains = {g for p in cross for g in p}
batches = (m + 7) // 8
padded = np.zeros(batches * 8, bool)
padded[:m] = touching
sorted_work = int(padded.reshape(-1, 8).any(axis=1).sum())
grouped_work = sum((int(touching[b:b + 256].sum()) + 7) // 8 for b in range(0, m, 256))
print(f"grains {n}, Verlet pairs {m}, touching {int(touching.sum())}")
print(f"2-way split in index order: {len(cross)} pairs join the halves, {len(grains)} grains in such a pair")
print(f"SIMD batches of 8: {batches}; with a touching pair: {sorted_work} in (i, j) order, "
      f"{grouped_work} with touching pairs first in each 256-pair block")
