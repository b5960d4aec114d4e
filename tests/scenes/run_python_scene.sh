#!/usr/bin/env bash
# run_python_scene.sh QUASIGRAN BUILD: `quasigran run SCENE.py` runs python3 with the build tree's
# python package directory first on PYTHONPATH (ahead of the caller's PYTHONPATH) and forwards
# the script's exit status (tests/scenes/sys_path.py exits 7 when the path is right).
set -uo pipefail
qg=$1 build=$2
here=$(cd "$(dirname "$0")" && pwd)
export QG_EXPECT_PYTHON_DIR=$build/python QG_EXPECT_AFTER=/tmp
PYTHONPATH=/tmp "$qg" run "$here/sys_path.py"; rc=$?
if [[ $rc -ne 7 ]]; then echo "expected exit status 7 from the scene, got $rc"; exit 1; fi
echo ok
