#!/usr/bin/python3
"""Plots a triaxial study written by `quasigran run SCENE` (job triax): reads OUT/index.json and
writes OUT/<y>-vs-<x>.png for q/P, eps_v and z* against eps_a (and, with plot_rescaled, against
eps_a (P0/P)^(2/3), P0 = 100 kPa: SPEC §7 check 2). One colour per combination of the parameters
that vary across the runs; the seeds of a combination share its colour."""
import csv
import json
import os
import sys

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402

P0 = 100e3
PARAMS = ["protocol", "pressure", "inertia", "zeta", "ncc"]


def label(run, varying):
    parts = []
    for p in varying:
        v = run[p]
        if p == "pressure":
            parts.append(f"P={v / 1e3:g} kPa")
        elif p == "inertia":
            parts.append(f"I={v:g}")
        elif p == "zeta":
            parts.append(f"zeta={v:g}")
        elif p == "ncc":
            parts.append("NCC" if v else "full")
        else:
            parts.append(str(v))
    return ", ".join(parts) or run["protocol"]


def read(path):
    with open(path) as f:
        rows = list(csv.DictReader(f))
    return {k: [float(r[k]) for r in rows] for k in rows[0]} if rows else {}


def main(index_path):
    out = os.path.dirname(index_path)
    study = json.load(open(index_path))
    runs = study["runs"]
    if not runs:
        return
    varying = [p for p in PARAMS if len({json.dumps(r[p]) for r in runs}) > 1]
    groups = []
    for r in runs:
        key = label(r, varying)
        if key not in groups:
            groups.append(key)
    colours = plt.get_cmap("tab10" if len(groups) <= 10 else "tab20").colors
    styles = {"A": "-", "C": "--"}
    data = [(r, read(os.path.join(out, r["csv"]))) for r in runs]
    xmax = study.get("plot_strain_max")
    xs = [("eps_a", "axial strain $\\varepsilon_a$", lambda r, d: d["eps_a"])]
    if study.get("plot_rescaled"):
        xs.append(("eps_a_rescaled", "$\\varepsilon_a (P_0/P)^{2/3}$, $P_0$ = 100 kPa",
                   lambda r, d: [e * (P0 / r["pressure"]) ** (2 / 3) for e in d["eps_a"]]))
    ys = [("q_over_P", "$q/P$"), ("eps_v", "volumetric strain $\\varepsilon_v$ (contraction > 0)"),
          ("z_star", "$z^*$")]
    for xname, xlabel, xf in xs:
        for yname, ylabel in ys:
            fig, ax = plt.subplots(figsize=(6.4, 4.4))
            seen = set()
            for r, d in data:
                if not d:
                    continue
                key = label(r, varying)
                c = colours[groups.index(key) % len(colours)]
                ax.plot(xf(r, d), d[yname], color=c, lw=0.9, ls=styles.get(r["protocol"], "-"),
                        label=None if key in seen else key)
                seen.add(key)
            ax.set_xlabel(xlabel)
            ax.set_ylabel(ylabel)
            if xmax and xname == "eps_a":
                ax.set_xlim(left=min(0, ax.get_xlim()[0]), right=xmax)
            ax.set_title(study.get("title", ""), fontsize=10)
            ax.grid(alpha=0.3)
            ax.legend(fontsize=7)
            fig.tight_layout()
            fig.savefig(os.path.join(out, f"{yname}-vs-{xname}.png"), dpi=120)
            plt.close(fig)


if __name__ == "__main__":
    main(sys.argv[1])
