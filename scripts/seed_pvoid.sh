#!/usr/bin/env bash
# The seed scene to 10 ms once for each pressure of the voids (eos.p_void = gas, zero,
# ambient), side by side: docs/seed-case.md compares their figures 5 and 6.
#   scripts/seed_pvoid.sh [OUT_DIR] [THREADS_PER_RUN] [BUBBLY] [extra --set arguments...]
# Each run's log is OUT_DIR/VARIANT.log; the figures: scripts/plot_seed.py OUT_DIR/VARIANT 2.
set -uo pipefail
cd "$(dirname "$0")/.."
out=${1:-out/seed_pvoid}
threads=${2:-1}
bubbly=${3:-build/app/bubbly}
shift $(($# < 3 ? $# : 3))
mkdir -p "$out"
for v in gas zero ambient; do
  "$bubbly" run cases/decompression_1d.toml -o "$out/$v" --set "eos.p_void=$v" \
    --set "threads=$threads" --quiet "$@" >"$out/$v.log" 2>&1 &
done
wait
for v in gas zero ambient; do echo "$v: $(tail -n 1 "$out/$v.log" 2>/dev/null)"; done
