#!/usr/bin/env bash
# Regenerates docs/reproduction.md: runs every scene of data/scenes/paper/ (finished runs are
# kept, so this resumes), then scripts/reproduction.py. Needs build/bin/quasigran.
# Long: see docs/benchmarks.md (and docs/log/2026-12-14-triaxial-study-wall-time.md) for the
# wall time of each study.
set -euo pipefail
cd "$(dirname "$0")/.."
for scene in data/scenes/paper/*.toml; do
  build/bin/quasigran run "$scene"
done
scripts/reproduction.py
