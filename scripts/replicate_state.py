#!/usr/bin/python3
"""Replicates a state n1 x n2 x n3 times in its periodic cell (through the Python module).

    PYTHONPATH=build/python scripts/replicate_state.py IN.state OUT.state [--times 2,2,2]

Every grain is copied into each image cell, and so is every contact with its history
(deflection, normal force, tangential force, sliding flag): a contact i-j whose shortest image
crosses the cell face joins copy a of i to the copy of j in the neighbouring image. The copy is
the same packing in a cell n times larger (exactly periodic), so it is in equilibrium with the
same stresses: it tests how costs scale with N at a fixed network. Velocities and spins are copied
as they are (an equilibrium state's are ~0). Written atomically (quasigran.write_state).
"""
import argparse

import numpy as np
import quasigran as qg


def replicate(s, reps):
    n, m = len(s), len(s.contacts.i)
    L = np.array(s.cell.L)
    images = np.array([(a, b, c) for a in range(reps[0]) for b in range(reps[1]) for c in range(reps[2])])
    index = {tuple(im): k for k, im in enumerate(images)}
    out = s.resized_copy(len(images) * n, len(images) * m)
    out.cell.L[:] = L * reps
    out.cell.L0[:] = np.array(s.cell.L0) * reps
    for k, im in enumerate(images):
        g = slice(k * n, (k + 1) * n)
        out.positions[g] = s.positions + im * L
        out.radii[g], out.velocities[g], out.spins[g] = s.radii, s.velocities, s.spins
    c = s.contacts
    ci, cj = c.i.astype(np.int64), c.j.astype(np.int64)
    d = s.positions[cj] - s.positions[ci]
    shift = np.where(d > 0.5 * L, -1, np.where(d < -0.5 * L, 1, 0))  # the image of j the branch points to
    oc = out.contacts
    for k, im in enumerate(images):
        jm = (im + shift) % reps
        a = k * n + ci
        b = np.array([index[tuple(x)] for x in jm]) * n + cj
        swap = a > b  # keep i < j; the force is on j, so its tangential part changes sign
        rows = slice(k * m, (k + 1) * m)
        oc.i[rows], oc.j[rows] = np.where(swap, b, a), np.where(swap, a, b)
        oc.deflection[rows], oc.fn[rows], oc.sliding[rows] = c.deflection, c.fn, c.sliding
        oc.ft[rows] = np.where(swap[:, None], -c.ft, c.ft)
    return out


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("input")
    ap.add_argument("output")
    ap.add_argument("--times", default="2,2,2")
    args = ap.parse_args()
    reps = np.array([int(x) for x in args.times.split(",")])
    if len(reps) != 3 or reps.min() < 1:
        raise SystemExit("--times needs three positive integers")
    out = replicate(qg.read_state(args.input), reps)
    qg.write_state(out, args.output)
    print(f"{args.output}: {len(out)} grains, {len(out.contacts.i)} contacts")


if __name__ == "__main__":
    main()
