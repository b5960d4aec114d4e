#!/usr/bin/python3
"""Replicates a native state (docs/state-format.md) n1 x n2 x n3 times in its periodic cell.

    scripts/replicate_state.py IN.state OUT.state [--times 2,2,2]

Every grain is copied into each image cell, and so is every contact with its history
(deflection, normal force, tangential force, sliding flag): a contact i-j whose shortest image
crosses the cell face joins copy a of i to the copy of j in the neighbouring image. The copy is
the same packing in a cell n times larger (exactly periodic), so it is in equilibrium with the
same stresses: it tests how costs scale with N at a fixed network. Velocities are copied as they
are (an equilibrium state's are ~0). Written atomically with %.17g.
"""
import argparse
import os


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("input")
    ap.add_argument("output")
    ap.add_argument("--times", default="2,2,2")
    args = ap.parse_args()
    reps = [int(x) for x in args.times.split(",")]
    if len(reps) != 3 or min(reps) < 1:
        raise SystemExit("--times needs three positive integers")
    lines = open(args.input).read().splitlines()
    if not lines or lines[0].split()[:2] != ["quasigran-state", "1"]:
        raise SystemExit(f"{args.input}: not a version-1 native state")
    out, i = [], 0
    L = ref = None
    grains, contacts = [], []
    while i < len(lines):
        ln = lines[i]
        w = ln.split()
        if w and w[0] == "cell":
            L = [float(x) for x in w[1:4]]
            out.append("cell " + " ".join("%.17g" % (L[k] * reps[k]) for k in range(3)))
        elif w and w[0] == "reference_cell":
            ref = [float(x) for x in w[1:4]]
            out.append("reference_cell " + " ".join("%.17g" % (ref[k] * reps[k]) for k in range(3)))
        elif w and w[0] == "grains":
            n = int(w[1])
            grains = [[float(x) for x in lines[i + 1 + k].split()] for k in range(n)]
            i += n
            out.append(None)  # grains placeholder
        elif w and w[0] == "contacts":
            n = int(w[1])
            contacts = [lines[i + 1 + k].split() for k in range(n)]
            i += n
            out.append(None)  # contacts placeholder
        else:
            out.append(ln)
        i += 1
    if L is None:
        raise SystemExit(f"{args.input}: no cell line")
    n = len(grains)
    images = [(a, b, c) for a in range(reps[0]) for b in range(reps[1]) for c in range(reps[2])]
    index = {im: k for k, im in enumerate(images)}
    gl = []
    for im in images:
        for g in grains:
            x = [g[k] + im[k] * L[k] for k in range(3)]
            gl.append(" ".join("%.17g" % v for v in x + g[3:]))
    cl = []
    for im in images:
        for c in contacts:
            ci, cj = int(c[0]), int(c[1])
            xi, xj = grains[ci], grains[cj]
            shift = []
            for k in range(3):  # which image of j the shortest branch vector points to
                d = xj[k] - xi[k]
                s = -1 if d > 0.5 * L[k] else (1 if d < -0.5 * L[k] else 0)
                shift.append(s)
            jm = tuple((im[k] + shift[k]) % reps[k] for k in range(3))
            a, b = index[im] * n + ci, index[jm] * n + cj
            if a > b:  # keep i < j; the force is on j, so swap its sign
                a, b = b, a
                ft = ["%.17g" % -float(v) for v in c[4:7]]
                cl.append(" ".join([str(a), str(b), c[2], c[3]] + ft + c[7:]))
            else:
                cl.append(" ".join([str(a), str(b)] + c[2:]))
    text = []
    for ln in out:
        if ln is None and gl is not None:
            text.append(f"grains {len(gl)}")
            text.extend(gl)
            gl = None
        elif ln is None:
            text.append(f"contacts {len(cl)}")
            text.extend(cl)
        else:
            text.append(ln)
    tmp = args.output + ".tmp"
    with open(tmp, "w") as f:
        f.write("\n".join(text) + "\n")
    os.replace(tmp, args.output)
    print(f"{args.output}: {len(images) * n} grains, {len(images) * len(contacts)} contacts")


if __name__ == "__main__":
    main()
