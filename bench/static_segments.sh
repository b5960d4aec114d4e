#!/bin/bash
# Fixed segments of a static path: the cost of one solver against another on the same problems.
#
# A whole static path is chaotic: a variant that changes one accepted increment in its last
# digits sends every later increment elsewhere, and rounding alone moves a path's cost by ~20%
# (docs/log/2026-12-25-fixed-segments.md). Here every variant solves the same segments,
# each from the same written state:
#   1. once per OUT: the path of STATE is run by the reference binary (build/bin/quasigran, with
#      the caller's environment: make the starts with the reference's switches) to each start
#      q/P with --dq 0.05, and its last state written (OUT/q<start>.state, kept only when the
#      path reached it);
#   2. for each start and each DQ: `BIN static OUT/q<start>.state --q-max start+SPAN --dq DQ`,
#      into OUT/TAG/; one line per segment (increments, iterations, GMRES iterations, the
#      solver's CPU s) and their sums. Segments whose JSON exists are not rerun; a segment whose
#      run failed (exit status other than 0 or 2) is reported and marked missing.
# Differences between two variants then come from the segments where they differ, not from the
# path before them; a segment that halves in one variant and not in the other still dominates.
#
#   bench/static_segments.sh STATE OUT TAG [--bin BIN] [--starts "0.4 0.5 0.6 0.7"]
#       [--dq "0.05 0.1"] [--span 0.1] [--preconditioner amg]
# Environment variables set by the caller reach BIN (a patched build's switches, OMP_NUM_THREADS
# is set to 1). Example (the prepared 4000-grain A state, two binaries):
#   bench/static_segments.sh results/prep4000/A-1-100000.state results/seg base
#   bench/static_segments.sh results/prep4000/A-1-100000.state results/seg new --bin /tmp/quasigran-new
set -euo pipefail
usage() { sed -n '2,25s/^# \{0,1\}//p' "$0" >&2; exit 2; }
[ $# -ge 3 ] || usage
state=$1 out=$2 tag=$3
shift 3
root=$(cd "$(dirname "$0")/.." && pwd)
bin=$root/build/bin/quasigran starts="0.4 0.5 0.6 0.7" dqs="0.05 0.1" span=0.1 pre=amg
while [ $# -gt 0 ]; do
  [ $# -ge 2 ] || usage
  case $1 in
    --bin) bin=$2 ;;
    --starts) starts=$2 ;;
    --dq) dqs=$2 ;;
    --span) span=$2 ;;
    --preconditioner) pre=$2 ;;
    *) usage ;;
  esac
  shift 2
done
[ -f "$state" ] || { echo "static_segments: no state $state" >&2; exit 1; }
[ -x "$bin" ] || { echo "static_segments: no binary $bin" >&2; exit 1; }
export OMP_NUM_THREADS=1
names=""
mkdir -p "$out/$tag"
for q in $starts; do
  start=$out/q$q.state
  if [ ! -f "$start" ]; then
    "$root/build/bin/quasigran" static "$state" --q-max "$q" --dq 0.05 --preconditioner "$pre" \
      --state-out "$out/q$q.partial.state" --out "$out/q$q-path.csv" > "$out/q$q-path.log" 2>&1 || true
    if python3 -c "import json,sys; sys.exit(json.load(open(sys.argv[1]))['end'] != 'reached q-max')" "$out/q$q-path.json" 2> /dev/null; then
      mv "$out/q$q.partial.state" "$start"
    else
      rm -f "$out/q$q.partial.state"
      echo "static_segments: the path did not reach q/P $q (see $out/q$q-path.log)" >&2
      exit 1
    fi
  fi
  end=$(python3 -c "print(round($q + $span, 6))")
  for dq in $dqs; do
    base=$out/$tag/q$q-dq$dq
    names+=" q$q-dq$dq"
    [ -f "$base.json" ] && continue
    rc=0
    "$bin" static "$start" --q-max "$end" --dq "$dq" --preconditioner "$pre" --out "$base.csv" > "$base.log" 2>&1 || rc=$?
    if [ $rc -ne 0 ] && [ $rc -ne 2 ]; then
      echo "static_segments: segment q/P $q, dq $dq failed (exit $rc, see $base.log)" >&2
      rm -f "$base.json"
    fi
  done
done
python3 - "$out/$tag" $names <<'PY'
import json, os, sys
keys = ["increments", "newton_iterations", "continuation_iterations", "gmres_iterations", "cpu_seconds"]
total, missing = dict.fromkeys(keys, 0), []
print("| segment | end | increments | Newton it. | continuation it. | GMRES it. | CPU s |")
print("|---|---|---|---|---|---|---|")
for name in sys.argv[2:]:
    f = os.path.join(sys.argv[1], name + ".json")
    if not os.path.exists(f):
        missing.append(name)
        print(f"| {name} | missing (failed) | | | | | |")
        continue
    d = json.load(open(f))
    for k in keys:
        total[k] += d[k]
    print(f"| {name} | {d['end']} | {d['increments']} | {d['newton_iterations']} | {d['continuation_iterations']} "
          f"| {d['gmres_iterations']} | {d['cpu_seconds']:.1f} |")
if missing:
    print(f"static_segments: {len(missing)} segment(s) missing, the sums leave them out", file=sys.stderr)
print(f"| sum | | {total['increments']} | {total['newton_iterations']} | {total['continuation_iterations']} "
      f"| {total['gmres_iterations']} | {total['cpu_seconds']:.1f} |")
PY
