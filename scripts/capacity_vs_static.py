#!/usr/bin/python3
"""Table and figure: rigid-limit capacity against the static solver's end of regime I vs kappa.

Usage: PYTHONPATH=build/python scripts/capacity_vs_static.py DIR [QUASIGRAN]
DIR holds NAME.static.json / NAME.static.csv (quasigran static) and NAME.capacity.json
(quasigran capacity --json), as scripts/capacity_vs_static.sh writes them. kappa and P come from
the Python module's `info(STATE)` (`quasigran info STATE --json`; STATE: data/states/NAME.state or
DIR/NAME.state). QUASIGRAN, the CLI that capacity_vs_static.sh names, is not used.
Prints a markdown table, writes DIR/capacity_vs_static.png and DIR/table.md.
"""
import csv
import glob
import json
import os
import sys

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402

sys.path.append(os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "build", "python"))  # after PYTHONPATH
import quasigran as qg  # noqa: E402


def state_path(d, name):
    for p in (os.path.join("data/states", name + ".state"), os.path.join(d, name + ".state")):
        if os.path.exists(p):
            return p
    raise SystemExit("no state for " + name)


def main():
    d = sys.argv[1]
    rows = []
    for sj in sorted(glob.glob(os.path.join(d, "*.static.json"))):
        name = os.path.basename(sj)[: -len(".static.json")]
        st = json.load(open(sj))
        cj = os.path.join(d, name + ".capacity.json")
        cap = json.load(open(cj)) if os.path.exists(cj) and os.path.getsize(cj) else {}
        info = qg.info(state_path(d, name)).to_dict()
        path = list(csv.DictReader(open(os.path.join(d, name + ".static.csv"))))
        last = path[-1]
        rows.append(dict(name=name, P=info["pressure"], kappa=info["kappa"], z_star=info["coordination"]["z_star"],
                         q_static=st.get("q_over_P_peak", st.get("q_over_P_end", float("nan"))), reason=st.get("reason", "?"),
                         end=st.get("end", "?"), eps_a=float(last["eps_a"]), n_sliding=int(last["n_sliding"]),
                         n_open=int(last["n_open"]), increments=len(path) - 1, seconds=st.get("seconds", float("nan")),
                         q_cap=cap.get("q_over_p", float("nan")), q_cap_ub=cap.get("upper_bound", float("nan")),
                         cap_status=cap.get("status", "missing"),
                         curve=([float(x["eps_a"]) for x in path], [float(x["q_over_P"]) for x in path])))
    rows.sort(key=lambda r: r["kappa"])
    lines = ["| state | P (Pa) | kappa | z* | static end q/P | end | eps_a at end | sliding / open at end |"
             " capacity q/P (dual bound) | static / capacity | static s |",
             "|---|---|---|---|---|---|---|---|---|---|---|"]
    for r in rows:
        ratio = r["q_static"] / r["q_cap"] if r["q_cap"] == r["q_cap"] and r["q_cap"] else float("nan")
        lines.append(f"| {r['name']} | {r['P']:.4g} | {r['kappa']:.0f} | {r['z_star']:.3f} | {r['q_static']:.4f} |"
                     f" {r['end']} | {r['eps_a']:.3e} | {r['n_sliding']} / {r['n_open']} |"
                     f" {r['q_cap']:.4f} ({r['q_cap_ub']:.4f}) | {ratio:.3f} | {r['seconds']:.0f} |")
    table = "\n".join(lines)
    print(table)
    open(os.path.join(d, "table.md"), "w").write(table + "\n")

    fig, ax = plt.subplots(1, 3, figsize=(15, 4))
    k = [r["kappa"] for r in rows]
    ax[0].semilogx(k, [r["q_cap"] for r in rows], "o-", label="rigid capacity (Ipopt, certified)")
    ax[0].semilogx(k, [r["q_static"] for r in rows], "s-", label="static solver: end of regime I")
    for r in rows:
        ax[0].annotate(r["name"].split("-")[-1] + " Pa", (r["kappa"], r["q_static"]), fontsize=7,
                       textcoords="offset points", xytext=(3, -10))
    ax[0].set_xlabel("kappa = (E/(1-nu^2)/P)^(2/3)")
    ax[0].set_ylabel("q/P")
    ax[0].legend(fontsize=8)
    ax[0].set_title("500-grain A states (seed 1)")
    ax[1].semilogx(k, [r["q_static"] / r["q_cap"] for r in rows], "o-")
    ax[1].axhline(1, color="gray", lw=0.8)
    ax[1].set_xlabel("kappa")
    ax[1].set_ylabel("static end / rigid capacity")
    for r in rows:
        e, q = r["curve"]
        line, = ax[2].plot([x * r["kappa"] for x in e], q, lw=1, label=f"{r['name']} (kappa {r['kappa']:.3g})")
        if r["q_cap"] == r["q_cap"]:
            ax[2].axhline(r["q_cap"], color=line.get_color(), lw=0.6, ls="--")
    ax[2].set_xlabel("kappa x eps_a")
    ax[2].set_ylabel("q/P (static path; dashed: rigid capacity)")
    ax[2].legend(fontsize=6)
    fig.tight_layout()
    fig.savefig(os.path.join(d, "capacity_vs_static.png"), dpi=120)


if __name__ == "__main__":
    main()
