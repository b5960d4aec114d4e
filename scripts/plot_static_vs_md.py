#!/usr/bin/python3
"""Plots DIR/static.csv (static solver) against DIR/md_ncc.csv (MD, NCC): q/P and eps_v against
eps_a, to DIR/static_vs_md.png. Written by `quasigran run` (job static_vs_md)."""
import csv
import os
import sys

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402


def read(path):
    with open(path) as f:
        rows = list(csv.DictReader(f))
    return {k: [float(r[k]) for r in rows] for k in rows[0]}


def main(d):
    st = read(os.path.join(d, "static.csv"))
    md = read(os.path.join(d, "md_ncc.csv"))
    fig, ax = plt.subplots(1, 2, figsize=(10, 4))
    ax[0].plot(md["eps_a"], md["q_over_P"], "-", lw=1, label="MD, NCC")
    ax[0].plot(st["eps_a"], st["q_over_P"], "o", ms=4, label="static solver")
    ax[0].set_xlabel("$\\varepsilon_a$")
    ax[0].set_ylabel("$q/P$")
    ax[1].plot(md["eps_a"], md["eps_v"], "-", lw=1, label="MD, NCC")
    ax[1].plot(st["eps_a"], st["eps_v"], "o", ms=4, label="static solver")
    ax[1].set_xlabel("$\\varepsilon_a$")
    ax[1].set_ylabel("$\\varepsilon_v$")
    for a in ax:
        a.grid(alpha=0.3)
        a.legend()
    fig.tight_layout()
    fig.savefig(os.path.join(d, "static_vs_md.png"), dpi=120)


if __name__ == "__main__":
    main(sys.argv[1])
