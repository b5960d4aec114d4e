#!/bin/bash
# A 32 000-grain sample prepared and loaded through LAMMPS, read back and analysed by Quasigran,
# with Quasigran's own compression and triaxial test beside it (docs/lammps.md, "A 32 000-grain
# sample prepared and loaded through LAMMPS").
#
#   scripts/lammps_32000.sh STATE_4000 OUT_DIR [RANKS]
#
# STATE_4000: a 4000-grain equilibrium state (e.g. prepare --protocol C --grains 4000 --seeds 1
# --pressures 100e3 gives A-1-100000.state); it is replicated 2 x 2 x 2 and dilated by 1.005 into
# a contact-free gas. Q=BINARY picks the quasigran binary (default build/bin/quasigran); the
# Python module is build/python. Each step's time and peak memory go to OUT_DIR/*.time.
set -euo pipefail
here=$(cd "$(dirname "$0")/.." && pwd)
Q=${Q:-$here/build/bin/quasigran}
state=$1 out=$2 ranks=${3:-1}
export OMP_NUM_THREADS=1 PYTHONPATH=$here/build/python
mkdir -p "$out" && cd "$out"
T() { local name=$1; shift; /usr/bin/time -f "%e s wall, %U s user, %M kB" -o "$name.time" "$@"; }
mpi() { mpirun --allow-run-as-root -np "$ranks" lmp "$@"; }
/usr/bin/python3 "$here/scripts/replicate_state.py" "$state" R32.state --times 2,2,2
/usr/bin/python3 "$here/scripts/dilate_state.py" R32.state gas32.state
"$Q" export-lammps gas32.state --job compress --pressure 1e5 --mu 0.3 --zeta 0.7 --control-inertia 1e-2 --out lmpC32
T lmpC32 mpi -in lmpC32/in.compress -log lmpC32/log.lammps -screen lmpC32/screen.txt
"$Q" import-lammps lmpC32/final.atoms.dump --contacts lmpC32/final.contacts.dump --like lmpC32/packing.data --out C32.state
T qgC32 "$Q" compress gas32.state --pressure 1e5 --mu 0.3 --zeta 0.7 --control-inertia 1e-2 --out qgC32.state 2> qgC32.log
"$Q" export-lammps C32.state --job triax --inertia 1e-4 --zeta 0.7 --strain-max 2e-3 --settle-steps 300000 --out lmpT32
T lmpT32 mpi -in lmpT32/in.triax -log lmpT32/log.lammps -screen lmpT32/screen.txt
"$Q" import-lammps lmpT32/final.atoms.dump --contacts lmpT32/final.contacts.dump --like C32.state --out T32-end.state
T qgT32 "$Q" triax C32.state --inertia 1e-4 --zeta 0.7 --strain-max 2e-3 --out qgT32.csv 2> qgT32.log
/usr/bin/python3 "$here/scripts/compare_lammps_triax.py" qgT32.csv lmpT32/triax.csv --at 1e-4,5e-4,1e-3,2e-3 | tee compare32.txt
# The analyses of the LAMMPS-compressed state (the triaxial end state is a dynamic snapshot, not an
# equilibrium: moduli refuses it). indeterminacy's boundary distance (a second QR) needs more than
# 24 GB at this size: the counts only.
T moduli-C32 "$Q" moduli C32.state > moduli-C32.txt
T indeterminacy-C32 "$Q" indeterminacy C32.state --no-distance > indeterminacy-C32.txt
