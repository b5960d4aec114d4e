#!/usr/bin/env python3
"""Limit load of the static path against the peak of MD NCC at vanishing inertia (issue 14).

For each state, with the Python module (one thread): `static_path(STATE, q_max=Q, dq=DQ)` (its
q/P peak and end; `quasigran static`), and `triax(STATE, ncc=True, inertia=I)` for each I (their
peak while the sample is held; `quasigran triax`), the MD peak extrapolated linearly in I to
I = 0. Each run writes the files the CLI writes (BASE.csv and its summary JSON); runs whose
summary exists are not redone. Writes OUT_DIR/limit_load_vs_md.csv and a markdown table on stdout.

usage: limit_load_vs_md.py OUT_DIR STATE... [--dq 0.1 --dq 0.05] [--inertia 1e-5 --inertia 3e-6]
                           [--module DIR]
The module: --module DIR (a directory holding the package quasigran/, e.g. a copy of another
build's build/python, to compare two), else the one on PYTHONPATH, else build/python.
"""
import argparse, csv, json, os, sys

ap = argparse.ArgumentParser()
ap.add_argument("out")
ap.add_argument("states", nargs="+")
ap.add_argument("--dq", type=float, action="append")
ap.add_argument("--inertia", type=float, action="append")
ap.add_argument("--q-max", type=float, default=3.0)
ap.add_argument("--strain-max", type=float, default=2e-3)
ap.add_argument("--module", help="directory holding the Python package quasigran/")
ap.add_argument("--cli", help=argparse.SUPPRESS)  # the CLI binary of the version that shelled out
args = ap.parse_args()
if args.cli:
    ap.error("--cli: the runs are the Python module's now; give --module DIR (a copy of build/python)")
os.environ.setdefault("OMP_NUM_THREADS", "1")  # before the module (and its OpenMP runtime) loads
if args.module:
    sys.path.insert(0, args.module)
sys.path.append(os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "build", "python"))
import quasigran as qg  # noqa: E402
dqs = args.dq or [0.1]
inertias = args.inertia or [1e-5, 3e-6]
os.makedirs(args.out, exist_ok=True)

def reporter(label):
    """A progress callback: one stderr line per report of the run (q/P and eps_a where given),
    so that a long static path or MD run shows that it goes on."""
    def report(event):
        if event.get("kind") != "progress":
            return
        parts = [f"{k} {event[k]:.6g}" for k in ("increment", "q_over_P", "eps_a") if isinstance(event.get(k), (int, float))]
        print(f"limit_load_vs_md: {label}: {event.get('stage', '')} " + ", ".join(parts), file=sys.stderr, flush=True)
    return report

def run(call):
    """A run of the module; an error (what the CLI reported and exited 1 with) is printed, and
    its summary is then missing, as before."""
    try:
        call()
    except qg.Error as e:
        print(f"limit_load_vs_md: {e}", file=sys.stderr)

rows = []
for st in args.states:
    name = os.path.basename(os.path.dirname(st)) + "-" + os.path.basename(st).replace(".state", "")
    md = {}
    for I in inertias:
        base = os.path.join(args.out, f"{name}-md-{I:g}")
        if not os.path.exists(base + ".summary.json"):
            run(lambda: qg.triax(st, ncc=True, inertia=I, strain_max=args.strain_max, out=base + ".csv",
                                 progress=reporter(f"{name} MD NCC I {I:g}")))
        j = json.load(open(base + ".summary.json"))
        md[I] = (j["peak_q_over_P"], j["eps_a_at_peak"], j["end_reason"], j["wall_seconds"])
    i1, i2 = sorted(inertias)[:2] if len(inertias) > 1 else (inertias[0], inertias[0])
    q1, q2 = md[i1][0], md[i2][0]
    q0 = q1 - (q2 - q1) / (i2 - i1) * i1 if i2 != i1 else q1
    for dq in dqs:
        base = os.path.join(args.out, f"{name}-static-{dq:g}")
        if not os.path.exists(base + ".json"):
            run(lambda: qg.static_path(st, q_max=args.q_max, dq=dq, out=base + ".csv",
                                       progress=reporter(f"{name} static dq {dq:g}")))
        j = json.load(open(base + ".json"))
        row = {"state": st, "dq": dq, "static_end": j["end"], "static_peak": j["q_over_P_peak"],
               "static_cpu_s": j["cpu_seconds"], "renetworks": j.get("renetworks", 0),
               "relaxations": j.get("relaxations", 0)}
        for I in inertias:
            row[f"md_peak_I{I:g}"] = md[I][0]
            row[f"md_end_I{I:g}"] = md[I][2]
            row[f"md_wall_s_I{I:g}"] = md[I][3]
        row["md_peak_I0"] = q0
        row["gap"] = j["q_over_P_peak"] - q0
        rows.append(row)
        print(json.dumps(row), file=sys.stderr, flush=True)

with open(os.path.join(args.out, "limit_load_vs_md.csv"), "w", newline="") as f:
    w = csv.DictWriter(f, fieldnames=list(rows[0].keys()))
    w.writeheader()
    w.writerows(rows)
hdr = "| state | dq | static end | static peak | " + " | ".join(f"MD NCC peak I={I:g}" for I in inertias) + \
      " | MD at I -> 0 | gap | static CPU s | renetworks / relaxations |"
print(hdr)
print("|" + "---|" * (hdr.count("|") - 1))
for r in rows:
    print(f"| {r['state']} | {r['dq']:g} | {r['static_end']} | {r['static_peak']:.4f} | " +
          " | ".join(f"{r[f'md_peak_I{I:g}']:.4f}" for I in inertias) +
          f" | {r['md_peak_I0']:.4f} | {r['gap']:+.4f} | {r['static_cpu_s']:.0f} | {r['renetworks']} / {r['relaxations']} |")
