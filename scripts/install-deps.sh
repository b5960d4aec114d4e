#!/usr/bin/env bash
# Installs the Debian 12 packages Quasigran builds and tests with (skips apt when all are present).
set -euo pipefail
packages=(build-essential cmake pkg-config libeigen3-dev libsuitesparse-dev coinor-libipopt-dev
          libgtest-dev libbenchmark-dev libopenblas0-pthread libcli11-dev nlohmann-json3-dev libtomlplusplus-dev
          python3-matplotlib lammps openmpi-bin
          pybind11-dev python3-dev python3-pytest python3-numpy
          libhypre-dev)   # the static path's AMG preconditioner (--preconditioner amg, and auto on large networks)
missing=()
for p in "${packages[@]}"; do
  dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
done
if ((${#missing[@]} == 0)); then exit 0; fi
echo "installing: ${missing[*]}" >&2
sudo=""
[[ $(id -u) -eq 0 ]] || sudo="sudo"
$sudo apt-get update -q
DEBIAN_FRONTEND=noninteractive $sudo apt-get install -y -q --no-install-recommends "${missing[@]}"
