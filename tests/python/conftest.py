"""Shared fixtures of the Python tests: the CLI, the data folder, the reference state."""
import os
import pathlib

import pytest

ROOT = pathlib.Path(__file__).resolve().parents[2]
DATA = pathlib.Path(os.environ.get("QG_DATA_DIR", ROOT / "data"))


def _cli():
    if "QG_CLI" in os.environ:
        return os.environ["QG_CLI"]
    for build in ("build", "build-release"):
        p = ROOT / build / "bin" / "quasigran"
        if p.exists():
            return str(p)
    pytest.skip("no quasigran CLI found (set QG_CLI)")


@pytest.fixture(scope="session")
def cli():
    return _cli()


@pytest.fixture(scope="session")
def data():
    return DATA


@pytest.fixture(scope="session")
def state_a():
    """The default scene's equilibrium state at P = 100 kPa."""
    return DATA / "states" / "A-1-100000.state"
