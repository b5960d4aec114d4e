#!/usr/bin/python3
"""Speed against error: the static solver at several increment sizes and MD NCC at several
inertia numbers, from one equilibrium state, along the same triaxial path up to q/P = q_max.

Error of a run: the largest relative deviation of its axial strain from the reference at the
check loads q/P = q_max/4, q_max/2, 3 q_max/4, q_max, where the reference is the static solver
with the finest increment (its own convergence is reported: the next-finest run's error), or
with --reference-substeps M the static solver at the finest increment with the law in M
sub-steps (a one-step reference at dq 0.00625 was found off by 1.5e-4 on a 4000-grain A state:
docs/static-solver.md, "Sub-stepping the law").
Cost: CPU seconds of each run, in this process (time.process_time() around the module's call,
which reads the state, runs and writes the files, as the CLI did), one thread
(OMP_NUM_THREADS=1, OPENBLAS_NUM_THREADS=1, set before the module loads), so that a shared
machine inflates neither much.

    bench/static_vs_md_speed.py STATE --out DIR [--q-max 0.8] [--dq 0.4,0.2,...]
        [--inertia 1e-3,...] [--preconditioner auto|cholmod|amg] [--law-substeps M]
        [--figure docs/figures/speed_vs_error_NAME.png] [--module DIR]

The module is build/python's (or --module DIR: a copy of it, which keeps a long study safe from
rebuilds, or another build's, to compare two).

Writes DIR/runs/*, DIR/speed_vs_error.csv, DIR/speed_vs_error.png, prints a Markdown table.
Runs whose CSV already exists are not rerun (delete DIR/runs to redo them).
"""
import argparse
import csv
import json
import math
import os
import sys
import time

os.environ["OMP_NUM_THREADS"] = "1"  # before the module (and its OpenMP runtime) loads
os.environ["OPENBLAS_NUM_THREADS"] = "1"
ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
qg = None  # the module, imported by main() from --module


def load_module(directory):
    global qg
    sys.path.insert(0, directory)
    import quasigran
    qg = quasigran


def timed(call, log):
    """Runs call() (a module function) and returns its CPU seconds (time.process_time()), wall
    seconds and the result's exit status (the CLI's); LOG gets the progress reports, one JSON
    object a line, and LOG.time "CPU WALL STATUS"."""
    with open(log, "w") as f:
        def progress(event):
            f.write(json.dumps(event) + "\n")
        c0, w0 = time.process_time(), time.perf_counter()
        rc = call(progress).exit_status
        cpu, wall = time.process_time() - c0, time.perf_counter() - w0
    with open(log + ".time", "w") as f:
        f.write(f"{cpu} {wall} {rc}\n")
    return cpu, wall, rc


def read_time(log):
    """CPU seconds, wall seconds, exit status: "CPU WALL STATUS" (or "USER SYSTEM WALL STATUS",
    the files of the version that timed the CLI with /usr/bin/time)."""
    f = open(log + ".time").read().split()
    cpu = float(f[0]) + float(f[1]) if len(f) == 4 else float(f[0])
    return cpu, float(f[-2]), int(f[-1])


def read_curve(path):
    with open(path) as f:
        rows = list(csv.DictReader(f))
    return [(float(r["q_over_P"]), float(r["eps_a"]), float(r["eps_v"])) for r in rows]


def eps_at(curve, q):
    """Axial strain where q/P first reaches q (linear interpolation between rows)."""
    for (q0, e0, _), (q1, e1, _) in zip(curve, curve[1:]):
        if q0 < q <= q1 + 1e-6 and q1 > q0:  # q1 may fall short of a target by the state's own q/P
            return e0 + (e1 - e0) * (q - q0) / (q1 - q0)
    return math.nan


def interp(xs, ys, x):
    for x0, x1, y0, y1 in zip(xs, xs[1:], ys, ys[1:]):
        if x0 <= x <= x1 and x1 > x0:
            return y0 + (y1 - y0) * (x - x0) / (x1 - x0)
    return math.nan


def agreement_report(static, md, q_max):
    """q/P at equal eps_a; eps_a and eps_v at equal q/P (q/P >= 0.1), on the static rows."""
    md_rising = []
    for q, e, v in md:  # the first branch up to q_max, made monotonic in q for the inverse
        if md_rising and q <= md_rising[-1][0]:
            continue
        md_rising.append((q, e, v))
        if q >= q_max:
            break
    qd = erel = vrel = 0.0
    for q, e, v in static[1:]:
        qm = interp([r[1] for r in md], [r[0] for r in md], e)
        if math.isfinite(qm):
            qd = max(qd, abs(qm - q))
        if q >= 0.1 - 1e-9:
            em = interp([r[0] for r in md_rising], [r[1] for r in md_rising], q)
            vm = interp([r[0] for r in md_rising], [r[2] for r in md_rising], q)
            if math.isfinite(em):
                erel = max(erel, abs(em - e) / e)
            if math.isfinite(vm) and v > 0:
                vrel = max(vrel, abs(vm - v) / v)
    return {"max_q_diff": qd, "max_rel_eps_a_diff": erel, "max_rel_eps_v_diff": vrel}


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("state")
    ap.add_argument("--out", required=True)
    ap.add_argument("--q-max", type=float, default=0.8)
    ap.add_argument("--dq", default="0.4,0.2,0.1,0.05,0.025,0.0125")
    ap.add_argument("--inertia", default="1e-3,3e-4,1e-4,3e-5,1e-5")
    ap.add_argument("--zeta", type=float, default=0.7)
    ap.add_argument("--law-substeps", type=int, default=1,
                    help="the static path's (quasigran static --law-substeps); give each value its own --out")
    ap.add_argument("--preconditioner", default="auto", choices=["auto", "cholmod", "amg"],
                    help="the static path's (quasigran static --preconditioner); runs are cached by name: "
                         "give each choice its own --out")
    ap.add_argument("--reference-substeps", type=int, default=0,
                    help="measure the errors against a static run at the finest dq with the law in this many "
                         "sub-steps (0: the finest dq's run itself)")
    ap.add_argument("--figure", help="also write the figure here (docs/figures/speed_vs_error_NAME.png)")
    ap.add_argument("--module", default=os.path.join(ROOT, "build", "python"),
                    help="directory holding the Python package quasigran/ (default: build/python)")
    ap.add_argument("--quasigran", help=argparse.SUPPRESS)  # the CLI binary of the version that shelled out
    args = ap.parse_args()
    if args.quasigran:
        ap.error("--quasigran: the runs are the Python module's now; give --module DIR (a copy of build/python)")
    load_module(args.module)
    runs = os.path.join(args.out, "runs")
    os.makedirs(runs, exist_ok=True)
    dqs = sorted((float(x) for x in args.dq.split(",")), reverse=True)
    inertias = sorted((float(x) for x in args.inertia.split(",")), reverse=True)
    checks = [args.q_max * k / 4 for k in (1, 2, 3, 4)]

    results = []
    for dq in dqs:
        out = os.path.join(runs, f"static-dq{dq:g}.csv")
        log = out + ".log"
        js = out[:-4] + ".json"
        if os.path.exists(js) and json.load(open(js)).get("end") == "stopped":
            os.remove(out)  # an interrupted run is not a result
        if not os.path.exists(out):
            print(f"static dq {dq:g} ...", file=sys.stderr, flush=True)
            # the numbers as the CLI read them from "%g" words, so that the runs are the same
            timed(lambda progress: qg.static_path(args.state, q_max=float(f"{args.q_max:g}"), dq=float(f"{dq:g}"),
                                                  preconditioner=args.preconditioner,
                                                  law_substeps=args.law_substeps, out=out,
                                                  progress=progress), log)
        cpu, wall, rc = read_time(log)
        summ = json.load(open(out[:-4] + ".json"))
        results.append({"method": "static", "param": dq, "cpu": cpu, "wall": wall, "rc": rc,
                        "curve": read_curve(out), "detail": summ})
    ref = results[-1]["curve"]
    ref_name = f"static dq {dqs[-1]:g}"
    if args.reference_substeps > 0:
        out = os.path.join(runs, f"static-ref-dq{dqs[-1]:g}-s{args.reference_substeps}.csv")
        log = out + ".log"
        js = out[:-4] + ".json"
        if os.path.exists(js) and json.load(open(js)).get("end") == "stopped":
            os.remove(out)
        if not os.path.exists(out):
            print(f"static reference dq {dqs[-1]:g}, {args.reference_substeps} law sub-steps ...", file=sys.stderr,
                  flush=True)
            timed(lambda progress: qg.static_path(args.state, q_max=float(f"{args.q_max:g}"), dq=float(f"{dqs[-1]:g}"),
                                                  preconditioner=args.preconditioner,
                                                  law_substeps=args.reference_substeps, out=out,
                                                  progress=progress), log)
        ref = read_curve(out)
        ref_name += f" with {args.reference_substeps} law sub-steps"
    eps_ref = [eps_at(ref, q) for q in checks]
    e_top = eps_ref[-1]
    for I in inertias:
        out = os.path.join(runs, f"md-I{I:g}.csv")
        log = out + ".log"
        if not os.path.exists(out):
            print(f"MD NCC I {I:g} ...", file=sys.stderr, flush=True)
            timed(lambda progress: qg.triax(args.state, ncc=True, inertia=float(f"{I:g}"), zeta=float(f"{args.zeta:g}"),
                                            strain_max=float(f"{1.3 * e_top:.6g}"),
                                            record_strain=float(f"{e_top / 400:.4g}"), out=out, progress=progress),
                  log)
        cpu, wall, rc = read_time(log)
        summ = json.load(open(out[:-4] + ".summary.json"))
        results.append({"method": "md_ncc", "param": I, "cpu": cpu, "wall": wall, "rc": rc,
                        "curve": read_curve(out), "detail": summ})

    table = []
    for r in results:
        errs = [abs(eps_at(r["curve"], q) - e) / e for q, e in zip(checks, eps_ref)]
        err = max(errs) if all(math.isfinite(x) for x in errs) else math.nan
        steps = r["detail"].get("steps", r["detail"].get("increments"))
        extra = ""
        if r["method"] == "static":
            d = r["detail"]
            extra = (f"{d.get('factorizations', '')} fact., {d.get('gmres_iterations', '')} GMRES, "
                     f"{d.get('end', '')}")
        table.append({"method": r["method"], "param": r["param"], "cpu_seconds": r["cpu"],
                      "wall_seconds": r["wall"], "error": err, "steps": steps, "extra": extra})
    with open(os.path.join(args.out, "speed_vs_error.csv"), "w") as f:
        w = csv.DictWriter(f, fieldnames=list(table[0].keys()))
        w.writeheader()
        w.writerows(table)

    print(f"state {args.state}; reference: {ref_name}, eps_a(q/P = {args.q_max:g}) = {e_top:.6g}")
    print("| method | dq or I | CPU s | wall s | max rel. error of eps_a | increments / steps | notes |")
    print("|---|---|---|---|---|---|---|")
    for t in table:
        ref_mark = (" (reference)" if t["method"] == "static" and t["param"] == dqs[-1]
                    and args.reference_substeps == 0 else "")
        print(f"| {t['method']} | {t['param']:g} | {t['cpu_seconds']:.2f} | {t['wall_seconds']:.2f} | "
              f"{t['error']:.2e}{ref_mark} | {t['steps']} | {t['extra']} |")

    # CPU seconds to reach given errors: log-log interpolation between the runs bracketing it
    # (the cheapest bracketing pair; nan when no run is that accurate).
    def cost_at(method, target):
        pts = sorted(((t["cpu_seconds"], t["error"]) for t in table
                      if t["method"] == method and t["error"] > 0 and math.isfinite(t["error"])))
        best = math.nan
        for (c0, e0) in pts:
            if e0 <= target:
                best = c0 if not math.isfinite(best) else min(best, c0)
        for (c0, e0), (c1, e1) in ((a, b) for a in pts for b in pts if a[1] > target >= b[1]):
            f = (math.log(e0) - math.log(target)) / (math.log(e0) - math.log(e1))
            c = math.exp(math.log(c0) + f * (math.log(c1) - math.log(c0)))
            best = c if not math.isfinite(best) else min(best, c)
        return best
    def md_cost_at(target):
        c = cost_at("md_ncc", target)
        if math.isfinite(c):
            return c, False
        # Beyond the sweep: MD's error is measured to fall like I and its cost to grow like 1/I,
        # so cost ~ (cost x error of the most accurate run) / target (marked as extrapolated).
        pts = [t for t in table if t["method"] == "md_ncc" and math.isfinite(t["error"]) and t["error"] > 0]
        last = min(pts, key=lambda t: t["error"])
        return last["cpu_seconds"] * last["error"] / target, True
    costs = {}
    for target in (5e-3, 1e-3):
        cs = cost_at("static", target)
        cm, extrapolated = md_cost_at(target)
        costs[f"{target:g}"] = {"static_cpu": cs, "md_cpu": cm, "md_extrapolated": extrapolated,
                                "md_over_static": cm / cs}
        print(f"CPU to reach error {target:g}: static {cs:.3g} s, MD NCC {cm:.3g} s"
              f"{' (extrapolated, error ~ I)' if extrapolated else ''}, MD / static {cm / cs:.3g}")

    # Issue 5's agreement criteria, static reference against the lowest-I MD run, up to q_max.
    md = results[-1]
    agreement = agreement_report(ref, md["curve"], args.q_max)
    moduli = qg.moduli(args.state, diagonal=True).to_dict()
    e_m = moduli["exact"]["E_m"]
    slope = md["detail"]["initial_tangent_modulus"]
    agreement.update({"md_inertia": md["param"], "E_m": e_m, "md_initial_slope": slope,
                      "E_m_over_md_slope": e_m / slope, "reference_dq": dqs[-1],
                      "reference_law_substeps": max(1, args.reference_substeps),
                      "reference_eps_a_at_q_max": e_top,
                      "static_convergence": table[len(dqs) - 2]["error"] if len(dqs) > 1 else None,
                      "cpu_to_error": costs})
    with open(os.path.join(args.out, "agreement.json"), "w") as f:
        json.dump(agreement, f, indent=2)
    print(f"agreement, {ref_name} against MD NCC I {md['param']:g}, q/P <= {args.q_max:g}: "
          f"max |q/P diff| at equal eps_a {agreement['max_q_diff']:.4f}; "
          f"max rel. eps_a diff at equal q (q/P >= 0.1) {agreement['max_rel_eps_a_diff']:.4f}; "
          f"max rel. eps_v diff at equal q (q/P >= 0.1) {agreement['max_rel_eps_v_diff']:.4f}; "
          f"E_m {e_m / 1e6:.2f} MPa, MD initial slope {slope / 1e6:.2f} MPa, ratio {e_m / slope:.4f}")

    try:
        import matplotlib
    except ImportError:  # the table and agreement.json are written; the figure needs matplotlib
        print("no matplotlib: figure not drawn", file=sys.stderr)
        return
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    fig, ax = plt.subplots(figsize=(6, 4.5))
    for method, style, label in (("static", "o-", "static solver (dq)"), ("md_ncc", "s--", "MD NCC (I)")):
        pts = [t for t in table if t["method"] == method and t["error"] > 0 and math.isfinite(t["error"])]
        ax.loglog([t["cpu_seconds"] for t in pts], [t["error"] for t in pts], style, label=label)
        for t in pts:
            ax.annotate(f"{t['param']:g}", (t["cpu_seconds"], t["error"]), fontsize=7,
                        xytext=(3, 3), textcoords="offset points")
    ax.axhline(5e-3, color="grey", lw=0.8, ls=":")
    ax.set_xlabel("CPU seconds (one thread)")
    ax.set_ylabel(f"max relative error of eps_a at q/P <= {args.q_max:g}")
    ax.set_title(os.path.basename(args.state), fontsize=9)
    ax.legend()
    fig.tight_layout()
    png = os.path.join(args.out, "speed_vs_error.png")
    fig.savefig(png + ".tmp.png", dpi=120)
    os.replace(png + ".tmp.png", png)
    print(f"figure {png}")
    if args.figure:
        fig.savefig(args.figure + ".tmp.png", dpi=120)
        os.replace(args.figure + ".tmp.png", args.figure)
        print(f"figure {args.figure}")


if __name__ == "__main__":
    main()
