"""The static solver from Python against the CLI, bit for bit, on the default scene's state
A-1-100000 (data/states): moduli, and the static path --q-max 0.8 --dq 0.05; its progress
callback, bad options and an interrupt.

Keys excluded from the comparisons, wall-clock times that differ from run to run:
  moduli:       "seconds" (assembly, factor_and_condense)
  static path:  "seconds", "cpu_seconds", "relax_seconds", "factor_seconds", "gmres_seconds",
                "assembly_seconds", "setup_seconds", "precondition_seconds", "evaluate_seconds",
                "verify_seconds"
"""
import json
import os
import signal
import subprocess
import threading
import time

import numpy as np
import pytest

import quasigran as qg

MODULI_CLOCKS = {"seconds"}
PATH_CLOCKS = {"seconds", "cpu_seconds", "relax_seconds", "factor_seconds", "gmres_seconds",
               "assembly_seconds", "setup_seconds", "precondition_seconds", "evaluate_seconds",
               "verify_seconds"}


def without(d, keys):
    return {k: v for k, v in d.items() if k not in keys}


def run_cli(cli, *args, check=True):
    env = dict(os.environ, OMP_NUM_THREADS="1")
    return subprocess.run([cli, *map(str, args)], capture_output=True, text=True, check=check, env=env)


def test_moduli_equals_cli(cli, state_a):
    expected = json.loads(run_cli(cli, "moduli", "--json", state_a).stdout)
    m = qg.moduli(state_a)
    got = m.to_dict()
    assert set(got) == set(expected)
    assert without(got, MODULI_CLOCKS) == without(expected, MODULI_CLOCKS)
    assert m.C.shape == (6, 6) and np.array_equal(m.C, np.array(expected["C"]))
    assert np.array_equal(m.C_voigt, np.array(expected["C_voigt"]))
    assert m.E_m == expected["exact"]["E_m"] and m.poisson == expected["exact"]["nu_m"]
    assert m.bulk == expected["exact"]["bulk"] and m.shear == expected["exact"]["shear"]
    assert m.E_m_voigt == expected["voigt"]["E_m"] and m.bulk_voigt == expected["voigt"]["bulk"]
    d = qg.moduli(qg.read_state(state_a), diagonal=True, regularization=1e-9)
    assert d.C.shape == (3, 3)


@pytest.fixture(scope="module")
def cli_path(cli, state_a, tmp_path_factory):
    """The CLI's static path --q-max 0.8 --dq 0.05: its CSV and JSON files."""
    out = tmp_path_factory.mktemp("cli") / "path.csv"
    r = run_cli(cli, "static", state_a, "--q-max", 0.8, "--dq", 0.05, "--out", out, check=False)
    assert r.returncode in (0, 2), r.stderr
    return out, json.loads(out.with_suffix(".json").read_text())


def test_static_path_equals_cli(cli_path, state_a, tmp_path):
    cli_csv, cli_json = cli_path
    reports = []
    out = tmp_path / "path.csv"
    p = qg.static_path(state_a, q_max=0.8, dq=0.05, out=out, progress=reports.append)
    # The files: the CSV byte for byte, the JSON up to its clocks.
    assert out.read_bytes() == cli_csv.read_bytes()
    py_json = json.loads(out.with_suffix(".json").read_text())
    assert without(py_json, PATH_CLOCKS) == without(cli_json, PATH_CLOCKS)
    assert set(py_json) == set(cli_json)
    # The result: to_dict() is the JSON, records the CSV's columns at full precision.
    assert without(p.to_dict(), PATH_CLOCKS) == without(cli_json, PATH_CLOCKS)
    header, *rows = cli_csv.read_text().splitlines()
    names = header.split(",")
    assert list(p.records) == names
    assert all(len(p.records[n]) == len(rows) for n in names)
    formats = {n: "%.4g" for n in ("residual", "max_force", "max_torque", "stress_error", "coulomb_excess",
                                   "min_slip_work", "max_new_overlap")}
    ints = {"n_sliding", "n_open", "iterations", "halvings", "gmres_iterations", "factorizations",
            "n_new_contacts", "relax_md_steps", "det_sign", "negative_modes",
            "near_cone", "det_sign_near_cone"}
    for k, row in enumerate(rows):
        for n, text in zip(names, row.split(",")):
            fmt = "%.0f" if n in ints else formats.get(n, "%.10g")
            assert fmt % p.records[n][k] == text, (n, k)
    assert p.end == cli_json["end"] and p.reason == cli_json["reason"]
    assert p.q_end == cli_json["q_over_P_end"] and p.certificate == cli_json.get("rigid_capacity")
    assert len(p.final_state) == len(qg.read_state(state_a))
    # Progress: reports every 5 s of wall time, so only a path that long reports.
    for r in reports:
        assert r["stage"] == "static path" and 0 <= r["q_over_P"] <= 0.8 + 1e-12
    if p.to_dict()["seconds"] > 6:
        assert reports, "a path of more than 6 s made no progress report"


def test_progress_callback_is_called_and_may_stop(state_a):
    """A long path (small steps): the callback is called; an exception in it stops the run and
    propagates. Here the exception is the RuntimeError of a second call of the module while the
    first runs (one at a time)."""
    reports = []

    def progress(r):
        reports.append(r)
        qg.moduli(state_a)

    t0 = time.monotonic()
    with pytest.raises(RuntimeError, match="one at a time"):
        qg.static_path(state_a, q_max=0.8, dq=0.002, progress=progress)
    assert len(reports) == 1 and reports[0]["stage"] == "static path"
    assert set(reports[0]) >= {"increment", "q_over_P", "eps_a", "eps_v", "n_sliding", "n_open", "seconds"}
    assert time.monotonic() - t0 < 30
    assert qg.moduli(state_a).E_m > 0  # the module is usable again


@pytest.mark.parametrize("options,cli_args", [
    ({"q_max": -1}, ["--q-max", "-1"]),
    ({"q_max": 0.5, "unload_at": [0.7]}, ["--q-max", "0.5", "--unload-at", "0.7"]),
    ({"q_max": 0.5, "dq": 0.1, "increments": 5}, ["--q-max", "0.5", "--dq", "0.1", "--increments", "5"]),
    ({"path": "oedometric"}, ["--path", "oedometric"]),
    ({"tolerance": 1.0}, ["--tolerance", "1"]),
])
def test_bad_static_options_raise_the_cli_message(cli, data, options, cli_args):
    state = data / "states" / "A-1-10000.state"
    r = run_cli(cli, "static", state, *cli_args, check=False)
    assert r.returncode == 1
    with pytest.raises(qg.Error) as e:
        qg.static_path(state, **options)
    assert r.stderr.strip() == f"quasigran: error: {e.value}"


def test_bad_input_raises(cli, data, state_a):
    with pytest.raises(TypeError, match="q_maximum"):
        qg.static_path(state_a, q_maximum=0.8)
    with pytest.raises(TypeError, match="'q_max': expected float"):
        qg.static_path(state_a, q_max="0.8")
    with pytest.raises(TypeError, match="frobnicate"):
        qg.moduli(state_a, frobnicate=True)
    bad = data.parent / "tests" / "bad_inputs" / "not_in_equilibrium.state"
    r = run_cli(cli, "moduli", bad, check=False)
    with pytest.raises(ValueError) as e:
        qg.moduli(bad)
    assert r.stderr.strip() == f"quasigran: error: {e.value}"
    r = run_cli(cli, "moduli", state_a, "--regularization", "-1", check=False)
    with pytest.raises(qg.Error) as e:
        qg.moduli(state_a, regularization=-1)
    assert r.stderr.strip() == f"quasigran: error: {e.value}"


def test_interrupt_leaves_what_the_cli_leaves(cli, state_a, tmp_path):
    """SIGINT after the first progress report: the path stops at its next increment, writes its
    files and KeyboardInterrupt is raised; the CLI, interrupted the same way, leaves the same
    files with the same end."""
    args = ["--q-max", "0.8", "--dq", "0.002"]
    cli_dir = tmp_path / "cli"
    cli_dir.mkdir()
    env = dict(os.environ, OMP_NUM_THREADS="1")
    proc = subprocess.Popen([cli, "static", str(state_a), *args, "--out", str(cli_dir / "p.csv"),
                             "--state-out", str(cli_dir / "end.state")], stderr=subprocess.PIPE, text=True,
                            stdout=subprocess.DEVNULL, env=env)
    first = proc.stderr.readline()
    assert first.startswith("static: increment"), first
    proc.send_signal(signal.SIGINT)
    proc.stderr.read()
    assert proc.wait(timeout=60) == 2

    py_dir = tmp_path / "py"
    py_dir.mkdir()
    sent = []

    def progress(report):
        if not sent:
            sent.append(report)
            threading.Thread(target=os.kill, args=(os.getpid(), signal.SIGINT)).start()

    with pytest.raises(KeyboardInterrupt):
        qg.static_path(state_a, q_max=0.8, dq=0.002, out=py_dir / "p.csv", state_out=py_dir / "end.state",
                       progress=progress)
    assert sent
    assert sorted(p.name for p in py_dir.iterdir()) == sorted(p.name for p in cli_dir.iterdir())
    assert sorted(p.name for p in py_dir.iterdir()) == ["end.state", "p.csv", "p.json"]
    for d in (cli_dir, py_dir):
        summary = json.loads((d / "p.json").read_text())
        assert summary["end"] == "stopped" and not summary["reached_q_max"]
    # Python's own SIGINT handling is back: a KeyboardInterrupt outside any call.
    with pytest.raises(KeyboardInterrupt):
        os.kill(os.getpid(), signal.SIGINT)
        time.sleep(1)


def strip_clocks(j):
    """The indeterminacy/capacity JSON without its wall-clock keys: "seconds" (rank QR, capacity),
    and boundary_distance's "seconds_qr", "seconds_blocks"."""
    if isinstance(j, list):
        return [strip_clocks(x) for x in j]
    if isinstance(j, dict):
        return {k: strip_clocks(v) for k, v in j.items() if k not in ("seconds", "seconds_qr", "seconds_blocks")}
    return j


def test_indeterminacy_equals_cli(cli, data, state_a, tmp_path):
    expected = json.loads(run_cli(cli, "indeterminacy", "--json", state_a).stdout)
    reports = []
    r = qg.indeterminacy(str(state_a), progress=reports.append)
    assert strip_clocks(r.to_dict()) == strip_clocks(expected)
    assert r.h == expected["h"] and r.k == expected["k"]
    # Several states, one CSV row each, and the mobilization file: the same files.
    other = data / "states" / "A-1-10000.state"
    run_cli(cli, "indeterminacy", state_a, other, "--no-distance", "--bins", 10, "--csv", tmp_path / "cli.csv",
            "--mobilization", tmp_path / "cli-mob.json")
    rows = qg.indeterminacy([str(state_a), str(other)], no_distance=True, bins=10, csv=tmp_path / "py.csv",
                            mobilization=tmp_path / "py-mob.json")
    assert len(rows.rows) == 2 and list(rows.records["h"]) == [x["h"] for x in rows.rows]
    assert (tmp_path / "py.csv").read_bytes() == (tmp_path / "cli.csv").read_bytes()
    assert (tmp_path / "py-mob.json").read_bytes() == (tmp_path / "cli-mob.json").read_bytes()
    # A State object is named by its position.
    assert qg.indeterminacy(qg.read_state(state_a), no_distance=True).to_dict()["state"] == "<State 0>"


def test_indeterminacy_bad_options_raise_the_cli_message(cli, state_a):
    for options, args in (({"stress_rows": "some"}, ["--stress-rows", "some"]),
                          ({"block_tol": 5.0}, ["--block-tol", "5"]),
                          ({"statuses": ["a.txt", "b.txt"]}, ["--statuses", "a.txt", "--statuses", "b.txt"])):
        r = run_cli(cli, "indeterminacy", state_a, *args, check=False)
        with pytest.raises(qg.Error) as e:
            qg.indeterminacy(str(state_a), **options)
        assert r.returncode == 1 and r.stderr.strip() == f"quasigran: error: {e.value}"


def test_capacity_failure_raises_the_cli_message_after_writing(cli, state_a, tmp_path):
    """An iteration limit too small: the CLI prints, writes --out and fails; Python writes out=
    and raises the same message."""
    r = run_cli(cli, "capacity", state_a, "--max-iter", 3, "--out", tmp_path / "cli.json", check=False)
    assert r.returncode == 1
    with pytest.raises(qg.Error) as e:
        qg.capacity(state_a, max_iter=3, out=tmp_path / "py.json")
    assert r.stderr.strip().splitlines()[-1] == f"quasigran: error: {e.value}"
    cli_json = json.loads((tmp_path / "cli.json").read_text())
    py_json = json.loads((tmp_path / "py.json").read_text())
    assert strip_clocks(py_json) == strip_clocks(cli_json) and "critical_contacts" in py_json
    r = run_cli(cli, "capacity", state_a, "--pressure", -5, check=False)
    with pytest.raises(qg.Error) as e:
        qg.capacity(state_a, pressure=-5)
    assert r.stderr.strip() == f"quasigran: error: {e.value}"


def test_stability_option_equals_cli(cli, state_a, tmp_path):
    """static --stability: the same path, and the same stability columns, from Python and the CLI."""
    out = tmp_path / "cli.csv"
    run_cli(cli, "static", state_a, "--q-max", "0.3", "--dq", "0.1", "--stability", "--out", out)
    cli_json = json.loads(out.with_suffix(".json").read_text())
    p = qg.static_path(state_a, q_max=0.3, dq=0.1, stability=True)
    assert p.to_dict()["unstable_from"] == cli_json["unstable_from"]
    assert p.to_dict()["settings"]["stability"] is True
    header, *rows = out.read_text().splitlines()
    names = header.split(",")
    for n in ("det_sign", "negative_modes", "near_cone", "det_sign_near_cone"):
        k = names.index(n)
        assert [float(r.split(",")[k]) for r in rows] == list(p.records[n]), n
    # Checked at every record: the signs are never 0 (not checked) and the counts never -1.
    assert set(p.records["det_sign"]) <= {-1.0, 1.0}
    assert min(p.records["negative_modes"]) >= 0
    assert p.records["det_sign"][0] == 1.0 and p.records["negative_modes"][0] == 0.0


def test_law_substeps_and_preconditioner_equal_cli(cli, state_a, tmp_path):
    """--law-substeps and --preconditioner from Python and the CLI: the same path, and the
    summary says which preconditioner ran (auto keeps the factor on a 500-grain state)."""
    out = tmp_path / "cli.csv"
    run_cli(cli, "static", state_a, "--q-max", "0.2", "--dq", "0.1", "--law-substeps", "3", "--out", out)
    cli_json = json.loads(out.with_suffix(".json").read_text())
    p = qg.static_path(state_a, q_max=0.2, dq=0.1, law_substeps=3)
    d = p.to_dict()
    assert d["settings"]["law_substeps"] == 3 == cli_json["settings"]["law_substeps"]
    assert d["settings"]["preconditioner"] == "auto"
    assert d["preconditioner"] == cli_json["preconditioner"] == "cholmod"
    assert d["factor_nonzeros"] > 0
    header, *rows = out.read_text().splitlines()
    k = header.split(",").index("eps_a")
    assert [float(r.split(",")[k]) for r in rows] == pytest.approx(list(p.records["eps_a"]), rel=1e-8)  # CSV: 10 digits
    one = qg.static_path(state_a, q_max=0.2, dq=0.1)
    assert one.records["eps_a"][-1] != p.records["eps_a"][-1]  # the sub-steps changed the path
    with pytest.raises(Exception, match="law-substeps"):
        qg.static_path(state_a, q_max=0.2, dq=0.1, law_substeps=0)
