"""State, its numpy views, read/write and info: the Python module against the CLI."""
import json
import os
import subprocess

import numpy as np
import pytest

import quasigran as qg
from conftest import ROOT


def test_read_and_views_match_the_file(state_a):
    s = qg.read_state(state_a)
    n = len(s)
    assert s.positions.shape == (n, 3) and s.radii.shape == (n,)
    assert s.velocities.shape == (n, 3) and s.spins.shape == (n, 3)
    c = s.contacts
    m = len(c)
    assert m > 0 and c.ft.shape == (m, 3)
    assert c.i.dtype == np.int32 and c.sliding.dtype == np.bool_
    assert np.all(c.i < c.j) and np.all(c.deflection > 0) and np.all(c.fn >= 0)
    # The native file's grain lines: id x y z r ...
    assert np.all(s.radii > 0)
    assert np.all((s.positions >= 0) & (s.positions < s.cell.L))


def test_views_alias_the_state(state_a, tmp_path):
    s = qg.read_state(state_a)
    pos = s.positions
    assert not pos.flags.owndata and pos.flags.writeable
    x0 = float(pos[0, 0])
    pos[0, 0] = x0 * (1 + 1e-9)           # a (slightly) moved grain ...
    fn = s.contacts.fn
    fn[3] = 12.25                          # ... and a changed contact force
    s.contacts.ft[5, :] = [1.0, 2.0, 3.0]
    assert s.positions[0, 0] == pos[0, 0] and s.contacts.fn[3] == 12.25
    out = tmp_path / "changed.state"
    qg.write_state(s, out)
    t = qg.read_state(out)
    assert t.positions[0, 0] == x0 * (1 + 1e-9) != x0
    assert t.contacts.fn[3] == 12.25
    assert list(t.contacts.ft[5]) == [1.0, 2.0, 3.0]


def test_view_keeps_state_alive(state_a):
    radii = qg.read_state(state_a).radii  # the State has no other reference
    assert radii.base is not None and np.all(radii > 0)
    copy = qg.read_state(state_a)
    dup = copy.copy()
    dup.radii[0] *= 2
    assert dup.radii[0] == 2 * copy.radii[0]


def test_cell_and_material(state_a):
    s = qg.read_state(state_a)
    L = s.cell.L
    assert L.shape == (3,) and np.all(L > 0)
    assert abs(s.cell.volume - np.prod(L)) <= 1e-15 * s.cell.volume
    mat = s.material
    assert set(mat.to_dict()) == {"E", "nu", "mu", "density", "zeta"}
    mat.mu = 0.5
    assert s.material.mu == 0.5   # a reference into the State, not a copy


def test_info_equals_cli(cli, state_a):
    cli_json = json.loads(subprocess.run([cli, "info", "--json", str(state_a)], check=True,
                                         capture_output=True, text=True).stdout)
    assert qg.info(state_a).to_dict() == cli_json
    assert qg.info(qg.read_state(state_a)).to_dict() == cli_json


@pytest.mark.parametrize("ext", ["state", "data", "dump", "vtk"])
def test_write_state_formats_equal_convert(cli, state_a, tmp_path, ext):
    py_out, cli_out = tmp_path / f"py.{ext}", tmp_path / f"cli.{ext}"
    qg.write_state(qg.read_state(state_a), py_out)
    subprocess.run([cli, "convert", str(state_a), str(cli_out)], check=True)
    assert py_out.read_bytes() == cli_out.read_bytes()


def test_bad_path_raises_the_cli_message(cli, tmp_path):
    missing = str(tmp_path / "does_not_exist.state")
    r = subprocess.run([cli, "info", missing], capture_output=True, text=True)
    assert r.returncode != 0
    with pytest.raises(qg.Error) as e:
        qg.read_state(missing)
    assert isinstance(e.value, ValueError)
    assert r.stderr.strip() == f"quasigran: error: {e.value}"
    with pytest.raises(ValueError):
        qg.info(missing)
    with pytest.raises(qg.Error, match="unknown"):
        qg.write_state(qg.State(), tmp_path / "x.unknown")
    with pytest.raises(TypeError):
        qg.info(42)


def test_read_without_validation_takes_what_the_checks_refuse(cli, state_a, tmp_path):
    # Grain 1 moved onto grain 0: "far inside each other", refused by the CLI and read_state.
    s = qg.read_state(state_a)
    s.positions[1] = s.positions[0] + 0.1 * s.radii[0]
    path = tmp_path / "overlap.state"
    qg.write_state(s, path)
    cli_run = subprocess.run([cli, "info", str(path)], capture_output=True, text=True)
    assert cli_run.returncode == 1
    with pytest.raises(qg.Error) as e:
        qg.read_state(path)
    assert str(e.value) in cli_run.stderr
    raw = qg.read_state(path, validate=False)
    assert np.array_equal(raw.positions, s.positions) and np.array_equal(raw.contacts.fn, s.contacts.fn)


def test_resized_copy_builds_a_replicated_state_with_the_same_moduli(state_a, tmp_path):
    # scripts/replicate_state.py through the module: a 2x1x1 copy of the packing in a cell twice
    # as long is the same periodic packing, so its moduli equal the original's.
    import importlib.util
    spec = importlib.util.spec_from_file_location("replicate_state", ROOT / "scripts" / "replicate_state.py")
    rep = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(rep)
    s = qg.read_state(state_a)
    big = rep.replicate(s, np.array([2, 1, 1]))
    assert len(big) == 2 * len(s) and len(big.contacts.i) == 2 * len(s.contacts.i)
    assert len(s) == 500  # the original is untouched
    path = tmp_path / "big.state"
    qg.write_state(big, path)
    big = qg.read_state(path)  # validated
    assert qg.moduli(big).E_m == pytest.approx(qg.moduli(s).E_m, rel=1e-9)
