"""The MD commands from Python against the CLI, bit for bit (OMP_NUM_THREADS=1): a tiny gas and
its compression, and a short NCC triaxial test from the default scene's state A-1-100000; the
records against the CSVs, the progress callback, bad options, and Ctrl-C during a compression.

Each run happens in a directory of its own under the same relative file names, so that the
summaries' file names ("state_file", "csv") agree. Keys excluded from the comparisons, wall-clock
times that differ from run to run:
  compress:  "wall_seconds"
  triax:     "wall_seconds"
"""
import json
import os
import pathlib
import signal
import subprocess
import threading

import numpy as np
import pytest

import quasigran as qg

CLOCKS = {"wall_seconds"}
TRIAX = ["--ncc", "--inertia", "1e-5", "--zeta", "0.7", "--strain-max", "5e-5"]


def without(d, keys):
    return {k: v for k, v in d.items() if k not in keys}


def run_cli(cli, *args, cwd=None, check=True):
    env = dict(os.environ, OMP_NUM_THREADS="1")
    return subprocess.run([cli, *map(str, args)], capture_output=True, text=True, check=check, env=env, cwd=cwd)


def csv_columns(path):
    with open(path) as f:
        header = f.readline().strip().split(",")
    values = np.loadtxt(path, delimiter=",", skiprows=1, ndmin=2)
    return {name: values[:, k] for k, name in enumerate(header)}


@pytest.fixture(scope="module")
def compressed(cli, tmp_path_factory):
    """gas --grains 100 --seed 7 and compress --zeta 0.7 --max-steps 20000 (the budget runs out:
    an .unfinished state), by the CLI (in cli/) and by Python (in py/)."""
    cli_dir, py_dir = tmp_path_factory.mktemp("cli"), tmp_path_factory.mktemp("py")
    run_cli(cli, "gas", "--grains", 100, "--seed", 7, "--out", "gas.state", cwd=cli_dir)
    r = run_cli(cli, "compress", "gas.state", "--zeta", 0.7, "--max-steps", 20000, "--out", "c.state",
                cwd=cli_dir, check=False)
    assert r.returncode == 2, r.stderr
    cwd = os.getcwd()
    os.chdir(py_dir)
    try:
        g = qg.gas(grains=100, seed=7, out="gas.state")
        c = qg.compress(g.state, zeta=0.7, max_steps=20000, out="c.state")
    finally:
        os.chdir(cwd)
    return cli_dir, py_dir, g, c


def test_gas_and_compress_equal_cli(compressed):
    cli_dir, py_dir, g, c = compressed
    assert (py_dir / "gas.state").read_bytes() == (cli_dir / "gas.state").read_bytes()
    assert len(g.state) == 100 and g.to_dict() == {} and g.exit_status == 0
    for name in ("c.unfinished.state", "c.history.csv"):
        assert (py_dir / name).read_bytes() == (cli_dir / name).read_bytes(), name
    expected = json.loads((cli_dir / "c.summary.json").read_text())
    got = c.to_dict()
    assert set(got) == set(expected)
    assert without(got, CLOCKS) == without(expected, CLOCKS)
    assert got == json.loads((py_dir / "c.summary.json").read_text())
    assert not c.equilibrium and c.exit_status == 2 and c.state_file == "c.unfinished.state"
    assert not (py_dir / "c.state").exists() and got["steps"] == 20000
    # the final state is the one written
    qg.write_state(c.state, py_dir / "again.state")
    assert (py_dir / "again.state").read_bytes() == (cli_dir / "c.unfinished.state").read_bytes()


def test_compress_records_equal_csv(compressed):
    cli_dir, _, _, c = compressed
    expected = csv_columns(cli_dir / "c.history.csv")
    assert list(c.records) == list(expected)
    for name, column in expected.items():
        assert np.array_equal(c.records[name], column), name


@pytest.fixture(scope="module")
def triaxed(cli, state_a, tmp_path_factory):
    cli_dir, py_dir = tmp_path_factory.mktemp("cli-triax"), tmp_path_factory.mktemp("py-triax")
    run_cli(cli, "triax", state_a, *TRIAX, "--out", "t.csv", "--state-out", "end.state", cwd=cli_dir)
    events = []
    cwd = os.getcwd()
    os.chdir(py_dir)
    try:
        t = qg.triax(state_a, ncc=True, inertia=1e-5, zeta=0.7, strain_max=5e-5, out="t.csv",
                     state_out="end.state", progress=events.append)
    finally:
        os.chdir(cwd)
    return cli_dir, py_dir, t, events


def test_triax_equals_cli(triaxed):
    cli_dir, py_dir, t, _ = triaxed
    for name in ("t.csv", "end.state"):
        assert (py_dir / name).read_bytes() == (cli_dir / name).read_bytes(), name
    expected = json.loads((cli_dir / "t.summary.json").read_text())
    got = t.to_dict()
    assert set(got) == set(expected)
    assert without(got, CLOCKS) == without(expected, CLOCKS)
    assert t.end_reason == "strain_max" and t.exit_status == 0 and t.peak == expected["peak_q_over_P"]
    assert got["ncc"] is True and got["zeta"] == 0.7
    qg.write_state(t.state, py_dir / "again.state")
    assert (py_dir / "again.state").read_bytes() == (cli_dir / "end.state").read_bytes()


def test_triax_records_equal_csv(triaxed):
    cli_dir, _, t, _ = triaxed
    expected = csv_columns(cli_dir / "t.csv")
    assert list(t.records) == list(expected) and len(expected["eps_a"]) > 10
    for name, column in expected.items():
        assert np.array_equal(t.records[name], column), name


def test_progress_callback_is_called(triaxed):
    events = triaxed[3]
    assert events and all(e["stage"] == "triax" for e in events)
    start = events[0]
    assert start["kind"] == "start" and start["pressure"] == pytest.approx(1e5, rel=1e-3)


def test_bad_input_raises_the_cli_message(cli, state_a, tmp_path):
    # a value the job refuses: the same message
    r = run_cli(cli, "compress", state_a, "--pressure", -5, "--out", tmp_path / "x.state", check=False)
    assert r.returncode != 0
    with pytest.raises(qg.Error) as e:
        qg.compress(state_a, pressure=-5, out=tmp_path / "x.state")
    assert str(e.value) and str(e.value) in r.stderr and "pressure" in str(e.value)
    # a combination the job refuses
    r = run_cli(cli, "triax", state_a, "--save-states-every", 1e-3, "--out", tmp_path / "t.csv", check=False)
    with pytest.raises(qg.Error) as e:
        qg.triax(state_a, save_states_every=1e-3, out=tmp_path / "t.csv")
    assert r.returncode == 1 and r.stderr == f"quasigran: error: {e.value}\n"
    with pytest.raises(qg.Error, match="--out is required"):
        qg.compress(state_a)
    with pytest.raises(qg.Error, match="unknown protocol 'B'"):
        qg.prepare(protocol="B", grains=100, out=tmp_path / "prep")
    with pytest.raises(TypeError, match="strain_maxx"):
        qg.triax(state_a, strain_maxx=0.1)
    with pytest.raises(TypeError, match="ncc"):
        qg.triax(state_a, ncc="yes")


# A bad value of each MD command, by the CLI and by Python: the CLI exits 1 with
# "quasigran: error: MESSAGE", Python raises quasigran.Error(MESSAGE), MESSAGE naming the option.
# STATE stands for the default scene's state; OUT for a path in the test's directory.
BAD_VALUES = [
    ("gas", ["--grains", 1], dict(grains=1), "--grains: value must be in [2, 100000000] (got 1)"),
    ("gas", ["--solid-fraction", 0.5], dict(solid_fraction=0.5), "--solid-fraction"),
    ("gas", ["--diameter", 1e-3, "--size-distribution", "uniform:0.7e-3:1.3e-3"],
     dict(diameter=1e-3, size_distribution="uniform:0.7e-3:1.3e-3"), "--diameter excludes --size-distribution"),
    ("compress", ["STATE", "--dt-safety", 0.9], dict(dt_safety=0.9),
     "--dt-safety: value must be in [0.0001, 0.5] (got 0.9)"),
    ("compress", ["STATE", "--zeta", 2], dict(zeta=2.0), "--zeta: value must be in [0, 1] (got 2)"),
    ("compress", ["STATE", "--mu", -1], dict(mu=-1.0), "--mu: value must be non-negative (got -1)"),
    ("prepare", ["--grains", 1], dict(grains=1), "--grains"),
    ("prepare", ["--pressures", "1e5,-5"], dict(pressures=[1e5, -5]), "--pressures: value must be positive (got -5)"),
    ("triax", ["STATE", "--strain-max", 0.6], dict(strain_max=0.6),
     "--strain-max: value must be in [1e-09, 0.5] (got 0.6)"),
    ("triax", ["STATE", "--inertia", 0], dict(inertia=0.0), "--inertia: value must be in [1e-07, 1] (got 0)"),
    ("triax", ["STATE", "--control-bandwidth", 20], dict(control_bandwidth=20.0), "--control-bandwidth"),
    ("triax", ["STATE", "--max-steps", 0], dict(max_steps=0), "--max-steps: value must be positive (got 0)"),
]


@pytest.mark.parametrize("command,words,keywords,message", BAD_VALUES,
                         ids=[f"{c}-{next(iter(k))}" for c, _, k, _ in BAD_VALUES])
def test_bad_md_value_raises_the_cli_message(cli, state_a, tmp_path, command, words, keywords, message):
    out = {"gas": "x.state", "compress": "x.state", "prepare": "prep", "triax": "t.csv"}[command]
    words = [state_a if w == "STATE" else w for w in words] + ["--out", tmp_path / out]
    r = run_cli(cli, command, *words, cwd=tmp_path, check=False)
    call = {"gas": lambda: qg.gas(out=tmp_path / out, **keywords),
            "compress": lambda: qg.compress(state_a, out=tmp_path / out, **keywords),
            "prepare": lambda: qg.prepare(out=tmp_path / out, **keywords),
            "triax": lambda: qg.triax(state_a, out=tmp_path / out, **keywords)}[command]
    with pytest.raises(qg.Error) as e:
        call()
    assert str(e.value).startswith(message)
    assert r.returncode == 1 and r.stderr == f"quasigran: error: {e.value}\n"
    assert sorted(f.name for f in tmp_path.iterdir()) == []  # refused before anything was written


def test_unknown_or_mistyped_md_keyword_raises_type_error(state_a):
    with pytest.raises(TypeError, match=r"^gas\(\) got an unexpected keyword argument 'grain'$"):
        qg.gas(grain=100)
    with pytest.raises(TypeError, match=r"^compress\(\) got an unexpected keyword argument 'presure'$"):
        qg.compress(state_a, presure=1e5, out="never.state")
    with pytest.raises(TypeError, match=r"^prepare\(\) got an unexpected keyword argument 'json'$"):
        qg.prepare(json=True, out="never")
    with pytest.raises(TypeError, match=r"^triax\(\) argument 'max_steps': expected int, got 1.5$"):
        qg.triax(state_a, max_steps=1.5)
    with pytest.raises(TypeError, match=r"^triax\(\) argument 'reverse_at': expected list"):
        qg.triax(state_a, reverse_at="1e-3")


def interrupt_after_first_report(events):
    """A progress callback that sends SIGINT to this process, from another thread, once."""
    def progress(event):
        events.append(event)
        if len(events) == 1:
            threading.Thread(target=os.kill, args=(os.getpid(), signal.SIGINT)).start()
    return progress


def test_interrupted_compress_leaves_the_cli_files(cli, tmp_path):
    """Ctrl-C after the first progress report (5 s into a 1500-grain compression): the CLI and
    Python leave the same files, the state as .unfinished; Python raises KeyboardInterrupt."""
    cli_dir, py_dir = tmp_path / "cli", tmp_path / "py"
    cli_dir.mkdir(), py_dir.mkdir()
    g = qg.gas(grains=1500, seed=2)
    qg.write_state(g.state, cli_dir / "gas.state")
    env = dict(os.environ, OMP_NUM_THREADS="1")
    p = subprocess.Popen([cli, "compress", "gas.state", "--out", "c.state"], cwd=cli_dir, env=env,
                         stderr=subprocess.PIPE, text=True)
    first = p.stderr.readline()
    p.send_signal(signal.SIGINT)
    rest = p.communicate()[1]
    assert first.startswith("steps ") and p.returncode == 2 and "stopped after" in rest
    events = []
    with pytest.raises(KeyboardInterrupt):
        qg.compress(g.state, out=py_dir / "c.state", progress=interrupt_after_first_report(events))
    assert events[0]["stage"] == "compress" and events[0]["kind"] == "progress"
    names = sorted(f.name for f in py_dir.iterdir())
    assert names == sorted(f.name for f in cli_dir.iterdir() if f.name != "gas.state")
    assert names == ["c.history.csv", "c.summary.json", "c.unfinished.state"]
    summary = json.loads((py_dir / "c.summary.json").read_text())
    assert summary["stopped_by_signal"] is True and summary["equilibrium"] is False
    assert summary["state_file"] == str(py_dir / "c.unfinished.state")
    assert len(qg.read_state(py_dir / "c.unfinished.state")) == 1500


def test_run_scene_writes_what_the_cli_writes(cli, tmp_path):
    # The CI's static_vs_md scene (q/P to 0.3), from Python and from `quasigran run`, each into its
    # own directory: the same files, and to_dict() is the JSON the job wrote.
    data = pathlib.Path(os.environ.get("QG_DATA_DIR", pathlib.Path(__file__).resolve().parents[2] / "data"))
    text = (f'job = "static_vs_md"\nstate = "{data / "states" / "A-1-100000.state"}"\nout = "{{out}}"\n'
            '[static]\nq_max = 0.3\ndq = 0.1\n[md]\ninertia = 1e-5\n')
    for who in ("py", "cli"):
        (tmp_path / f"{who}.toml").write_text(text.replace("{out}", str(tmp_path / who)))
    events = []
    r = qg.run_scene(tmp_path / "py.toml", progress=events.append)
    subprocess.run([cli, "run", str(tmp_path / "cli.toml")], check=True, capture_output=True,
                   env=dict(os.environ, OMP_NUM_THREADS="1"))
    assert r.job == "static_vs_md" and r.exit_status == 0
    written = json.loads((tmp_path / "py" / "static_vs_md.json").read_text())
    assert r.to_dict() == written
    cli_json = json.loads((tmp_path / "cli" / "static_vs_md.json").read_text())
    strip = lambda d: {k: (strip(v) if isinstance(v, dict) else v) for k, v in d.items()
                       if k not in ("seconds", "wall_seconds", "cpu_seconds")}
    assert strip(written) == strip(cli_json)
    for f in ("static.csv", "md_ncc.csv"):
        assert (tmp_path / "py" / f).read_bytes() == (tmp_path / "cli" / f).read_bytes()
    assert any(e["stage"] == "static_vs_md" for e in events)
