#!/usr/bin/env bash
# Builds timed side by side on the seed scene's first 0.2 ms, on a machine with an NVIDIA GPU:
#   scripts/gpu_ab.sh OUT_DIR ROUNDS BUBBLY [BUBBLY ...]
# Each round runs every binary once, in turn (`--set backend=cuda`, the default layout), so
# that the machine's drift falls on all of them alike; then each once more with
# BUBBLY_GPU_PHASE_TIMES=1 (the phases' cycles per step). Writes OUT_DIR/K_ROUND/summary.json
# (K the binary's place in the list) and prints, per binary, the steps, the wall times in
# order, their median and the median time per step. Debian's python3 alone.
set -uo pipefail
out=$1
rounds=$2
shift 2
scene="$(dirname "$0")/../cases/decompression_1d.toml"
mkdir -p "$out"
for ((r = 1; r <= rounds; ++r)); do
  k=0
  for bubbly in "$@"; do
    timeout 120 "$bubbly" run "$scene" --set t_end=2e-4 --set 'times=[2e-4]' --quiet \
      --set backend=cuda -o "$out/${k}_$r" > /dev/null 2>&1 || echo "binary $k, round $r: failed"
    k=$((k + 1))
  done
done
k=0
for bubbly in "$@"; do
  BUBBLY_GPU_PHASE_TIMES=1 timeout 120 "$bubbly" run "$scene" --set t_end=2e-4 \
    --set 'times=[2e-4]' --quiet --set backend=cuda -o "$out/${k}_phases" > /dev/null 2>&1 ||
    echo "binary $k, phase times: failed"
  k=$((k + 1))
done
python3 - "$out" "$rounds" "$@" << 'PY'
import json, os, statistics, sys
out, rounds, binaries = sys.argv[1], int(sys.argv[2]), sys.argv[3:]
def summary(name):
    try:
        with open(os.path.join(out, name, "summary.json")) as f:
            return json.load(f)
    except (OSError, ValueError):
        return None
for k, path in enumerate(binaries):
    runs = [s for s in (summary(f"{k}_{r}") for r in range(1, rounds + 1)) if s]
    if not runs:
        print(f"{k} {path}: no run finished")
        continue
    walls = [s["wall_seconds"] for s in runs]
    steps = runs[0]["steps"]
    median = statistics.median(walls)
    print(f"{k} {path}: {steps} steps, wall " + ", ".join(f"{w:.3f}" for w in walls)
          + f" s; median {median:.3f} s, {1e6 * median / steps:.1f} us a step")
    timed = summary(f"{k}_phases")
    if timed:
        phases = {n: v for n, v in timed.get("counters", {}).items() if n.startswith("gpu_barrier_")}
        if phases:
            print("   cycles a step from barrier to barrier: "
                  + " ".join(f"{n[12:14]}:{v:.0f}" for n, v in sorted(phases.items())))
PY
