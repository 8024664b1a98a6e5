#!/usr/bin/env bash
# The pace of a run as it goes: every INTERVAL seconds (default 5), the wall seconds since this
# script started and the simulated time of the last row of RUN_DIR/probes.csv, appended to OUT,
# until RUN_DIR/summary.json appears (the run ended) or MAX_SAMPLES (default 2000) are taken.
#   scripts/run_rate.sh RUN_DIR OUT [INTERVAL [MAX_SAMPLES]] &
#   bubbly run SCENE -o RUN_DIR
# Seconds per simulated interval then come from differences of OUT's rows (docs/performance.md,
# "The seed scene to 10 ms, CPU"). Debian's coreutils and awk alone.
set -u
dir=$1
out=$2
interval=${3:-5}
max_samples=${4:-2000}
start=$(date +%s.%N)
for ((i = 0; i < max_samples; ++i)); do
  [ -f "$dir/summary.json" ] && break
  t=$(tail -n 1 "$dir/probes.csv" 2> /dev/null | cut -d, -f1)
  awk -v now="$(date +%s.%N)" -v start="$start" -v t="$t" \
    'BEGIN { if (t != "" && t != "t") printf "%.3f %s\n", now - start, t }' >> "$out"
  sleep "$interval"
done
