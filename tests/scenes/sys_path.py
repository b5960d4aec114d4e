"""A Python scene for `quasigran run SCENE.py` (tests/scenes/run_python_scene.sh): needs no module.
Exits 7 when the directory in QG_EXPECT_PYTHON_DIR (the build tree's python package directory)
comes first on sys.path after the script's own, before what PYTHONPATH held, and 3 otherwise,
so that the caller sees both the path and the exit status forwarded."""
import os
import sys

expected = os.path.realpath(os.environ["QG_EXPECT_PYTHON_DIR"])
paths = [os.path.realpath(p) for p in sys.path[1:]]
before = os.environ.get("QG_EXPECT_AFTER")
ok = paths and paths[0] == expected and (before is None or os.path.realpath(before) in paths[1:])
print("sys.path:", sys.path[:3], file=sys.stderr)
sys.exit(7 if ok else 3)
