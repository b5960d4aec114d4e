#!/usr/bin/python3
"""Force indeterminacy along an MD triaxial path (issue 6; docs/indeterminacy.md, "Along a
triaxial path"). One command:

    scripts/indeterminacy_path.py [--states DIR] [--out DIR] [--samples A-1-100000,C-1-100000]

For each sample, with the Python module (build/python): `triax` (I = 1e-4, zeta 0.7, to
eps_a = 0.0201; `quasigran triax`) saving its states at the strains of --save-at, then
`indeterminacy(STATE)` (`quasigran indeterminacy STATE --json`, kept as SAVED.indet.json) on the
initial state and on every saved one, with the state's own sliding flags (sliding contacts
counted as constraints: one force unknown each). Writes OUT/indeterminacy_path.csv and OUT/indeterminacy_path.png (h/DOF and
q/P against eps_a). Finished steps are kept (delete OUT/SAMPLE to redo one). Single-threaded:
OMP_NUM_THREADS=1 unless set. Wall time at N = 4000 on one core: ~13 min of MD and ~10 to 20 min
of SuiteSparseQR per sample."""
import argparse
import csv
import json
import os
import sys
import time

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
os.environ.setdefault("OMP_NUM_THREADS", "1")  # before the module (and its OpenMP runtime) loads
sys.path.append(os.path.join(ROOT, "build", "python"))  # after PYTHONPATH
import quasigran as qg  # noqa: E402

SAVE_AT = "1e-5,3e-5,1e-4,2e-4,5e-4,1e-3,2e-3,3e-3,5e-3,7e-3,1e-2,1.5e-2,2e-2"

ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
ap.add_argument("--states", default="/work/main/results/states-4000", help="directory of the prepared states")
ap.add_argument("--out", default=os.path.join(ROOT, "results", "indeterminacy-path"))
ap.add_argument("--samples", default="A-1-100000,C-1-100000")
ap.add_argument("--inertia", default="1e-4")
ap.add_argument("--zeta", default="0.7")
ap.add_argument("--strain-max", default="0.0201")
ap.add_argument("--save-at", default=SAVE_AT, help="axial strains where states are saved")
ap.add_argument("--plot-only", action="store_true", help="only rebuild the CSV and PNG from what is there")
ap.add_argument("--stop-after", type=float, default=0,
                help="start no new indeterminacy run after this many wall seconds (0: no limit); states are "
                     "taken coarse to fine (ends first, then bisecting), alternating between the samples")
args = ap.parse_args()
T0 = time.time()


def numbers(text):
    """A comma-separated option as the CLI reads it."""
    return [float(x) for x in text.split(",")]


def read_csv(path):
    with open(path) as f:
        return list(csv.DictReader(f))


def coarse_to_fine(n):
    """0, n-1, then the midpoints of the gaps, recursively: any prefix is spread over the path."""
    if n <= 2:
        return list(range(n))
    order, gaps = [0, n - 1], [(0, n - 1)]
    while gaps:
        nxt = []
        for a, b in gaps:
            if b - a > 1:
                m = (a + b) // 2
                order.append(m)
                nxt += [(a, m), (m, b)]
        gaps = nxt
    return order


def indeterminacy(state, out_json):
    if not os.path.exists(out_json):
        if args.plot_only or (args.stop_after > 0 and time.time() - T0 > args.stop_after):
            return None
        print(f"+ indeterminacy {state}", file=sys.stderr, flush=True)
        tmp = out_json + ".tmp"
        with open(tmp, "w") as f:
            json.dump(qg.indeterminacy(state).to_dict(), f, indent=2)
            f.write("\n")
        os.replace(tmp, out_json)
    return json.load(open(out_json))


rows, todo = [], []
for sample in args.samples.split(","):
    d = os.path.join(args.out, sample)
    os.makedirs(d, exist_ok=True)
    state0 = os.path.join(args.states, sample + ".state")
    summary = os.path.join(d, "triax.summary.json")
    if not os.path.exists(summary) and not args.plot_only:
        print(f"+ triax {state0}", file=sys.stderr, flush=True)
        qg.triax(state0, inertia=float(args.inertia), zeta=float(args.zeta), strain_max=float(args.strain_max),
                 out=os.path.join(d, "triax.csv"), save_states_at=numbers(args.save_at),
                 save_states_prefix=os.path.join(d, "path"))
    if not os.path.exists(os.path.join(d, "triax.csv")):
        continue
    first = read_csv(os.path.join(d, "triax.csv"))[0]
    points = [("initial", state0, first)]
    index = os.path.join(d, "path.index.csv")
    if os.path.exists(index):
        points += [(r["file"], os.path.join(d, r["file"]), r) for r in read_csv(index)]
    todo.append([(sample, d) + points[k] for k in coarse_to_fine(len(points))])

# Alternate between the samples, each coarse to fine.
queue = [p for group in zip(*[t + [None] * (max(map(len, todo)) - len(t)) for t in todo]) for p in group if p]
for sample, d, name, state, r in queue:
        j = indeterminacy(state, os.path.join(d, os.path.basename(state).replace(".state", ".indet.json")))
        if j is None:
            continue
        c = j["contacts"]
        rows.append({
            "sample": sample, "state": name, "eps_a": float(r["eps_a"]), "q_over_P": float(r["q_over_P"]),
            "eps_v": float(r["eps_v"]), "z": float(r["z"]), "z_star": float(r["z_star"]),
            "N_star": j["active_grains"], "sticking": c["sticking"], "n_sliding": c["sliding"],
            "sliding_fraction": c["sliding"] / max(1, c["sticking"] + c["sliding"]),
            "unknowns": j["unknowns"], "dofs": j["dofs"], "rank": j["rank"], "h": j["h"],
            "h_over_N_star": j["h_per_grain"], "h_over_DOF": j["h_per_dof"], "k": j["k"],
            "k_nontrivial": j["nontrivial_mechanisms"], "spqr_seconds": j["seconds"]})

rows.sort(key=lambda r: (r["sample"], r["eps_a"]))
if not rows:
    sys.exit("indeterminacy_path: nothing to tabulate yet")
out_csv = os.path.join(args.out, "indeterminacy_path.csv")
with open(out_csv, "w", newline="") as f:
    w = csv.DictWriter(f, fieldnames=list(rows[0]))
    w.writeheader()
    for r in rows:
        w.writerow({k: (f"{v:.6g}" if isinstance(v, float) else v) for k, v in r.items()})
print(f"wrote {out_csv}", file=sys.stderr)
for r in rows:
    print(f"{r['sample']:12s} eps_a {r['eps_a']:.3e}  q/P {r['q_over_P']:.3f}  z* {r['z_star']:.3f}  "
          f"sliding {r['n_sliding']:5d}  h {r['h']:6d}  h/N* {r['h_over_N_star']:.3f}  h/DOF {r['h_over_DOF']:.4f}  "
          f"k {r['k']}")

out_md = os.path.join(args.out, "indeterminacy_path.md")
with open(out_md, "w") as f:
    f.write("| sample | eps_a | q/P | z | z* | N* | sliding | unknowns - DOF | h | h/N* | h/DOF | k (non-trivial) |\n")
    f.write("|---|---|---|---|---|---|---|---|---|---|---|---|\n")
    for r in rows:
        f.write(f"| {r['sample']} | {r['eps_a']:.3g} | {r['q_over_P']:.3f} | {r['z']:.3f} | {r['z_star']:.3f} | "
                f"{r['N_star']} | {r['n_sliding']} ({r['sliding_fraction']:.3f}) | {r['unknowns'] - r['dofs']} | "
                f"{r['h']} | {r['h_over_N_star']:.3f} | {r['h_over_DOF']:.4f} | {r['k']} ({r['k_nontrivial']}) |\n")
print(f"wrote {out_md}", file=sys.stderr)

import matplotlib  # noqa: E402

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402

fig, (ax1, ax2) = plt.subplots(2, 1, figsize=(7, 7), sharex=True)
floor = 3e-6  # where the initial states (eps_a = 0) are drawn on the log axis
for sample, style in zip(sorted({r["sample"] for r in rows}), ["o-", "s--", "^-.", "v:"]):
    rs = sorted((r for r in rows if r["sample"] == sample), key=lambda r: r["eps_a"])
    e = [max(r["eps_a"], floor) for r in rs]
    ax1.plot(e, [r["h_over_DOF"] for r in rs], style, label=sample)
    line = ax2.plot(e, [r["q_over_P"] for r in rs], style[0], label=f"{sample}: saved states")[0]
    full = os.path.join(args.out, sample, "triax.csv")
    if os.path.exists(full):  # the whole MD curve, thin
        ts = [t for t in read_csv(full) if float(t["eps_a"]) >= floor]
        ax2.plot([float(t["eps_a"]) for t in ts], [float(t["q_over_P"]) for t in ts], "-", lw=0.8,
                 color=line.get_color(), label=f"{sample}: MD")
ax1.axhline(0.1, color="grey", lw=0.8, ls=":")
ax1.text(floor * 1.2, 0.105, "10% (the paper)", color="grey", fontsize=8)
ax1.set_ylabel("h / DOF (sliding contacts: 1 unknown)")
ax1.set_ylim(bottom=0)
ax2.set_ylabel("q / P")
ax2.set_xlabel(f"eps_a (initial state drawn at {floor:g})")
ax2.set_xscale("log")
for ax in (ax1, ax2):
    ax.grid(alpha=0.3)
    ax.legend()
ax1.set_title(f"Force indeterminacy along MD triaxial paths (N = 4000, I = {args.inertia})")
fig.tight_layout()
out_png = os.path.join(args.out, "indeterminacy_path.png")
fig.savefig(out_png, dpi=110)
print(f"wrote {out_png}", file=sys.stderr)
