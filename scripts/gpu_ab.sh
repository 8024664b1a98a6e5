#!/usr/bin/env bash
# Builds timed side by side on the seed scene's first 0.2 ms, on a machine with an NVIDIA GPU:
#   scripts/gpu_ab.sh OUT_DIR ROUNDS BUBBLY [BUBBLY ...]
# Each round runs every binary once, in turn (`--set backend=cuda`, the default layout), so
# that the machine's drift falls on all of them alike; then each once more with
# BUBBLY_GPU_PHASE_TIMES=1 (the phases' cycles per step). Writes the runs' summaries as
# OUT_DIR/K_ROUND.json and OUT_DIR/K_phases.json (K the binary's place in the list; the runs'
# folders, snapshots and all, go to a temporary folder, removed), prints each run's steps and
# wall time as it ends, then per binary the wall times, their median and the median time per
# step, and the kernels' own time (gpu_kernel_seconds) and its median. Debian's python3 alone.
#
# The runs load the kernels' module when the CUDA context is made (CUDA_MODULE_LOADING=EAGER
# unless the environment sets it), not in the first launch, as CUDA's default (lazy) would:
# there its cost falls inside the timed run, and it differs by build by tens of milliseconds
# (54 to 58 ms for main 1702051, 7 to 8 ms for 358fe07 on an H100: 5% of a 0.2 ms run, nothing
# of a 10 ms one; docs/gpu-tuning-log.md, "The phases forced inline in every kernel").
set -uo pipefail
export CUDA_MODULE_LOADING=${CUDA_MODULE_LOADING:-EAGER}
out=$1
rounds=$2
shift 2
scene="$(dirname "$0")/../cases/decompression_1d.toml"
mkdir -p "$out"
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
# One run of binary $1, its summary as OUT_DIR/$2.json; the rest are VAR=value settings of its
# environment.
run() {
  local bubbly=$1 name=$2
  shift 2
  if timeout 120 env "$@" "$bubbly" run "$scene" --set t_end=2e-4 --set 'times=[2e-4]' --quiet \
    --set backend=cuda -o "$work/$name" > /dev/null 2>&1; then
    cp "$work/$name/summary.json" "$out/$name.json"
    python3 -c 'import json, sys; s = json.load(open(sys.argv[1]))
print(sys.argv[2], s["steps"], "steps", s["wall_seconds"], "s")' "$out/$name.json" "$name ($bubbly):"
  else
    echo "$name ($bubbly): failed"
  fi
  rm -rf "${work:?}/$name"
}
for ((r = 1; r <= rounds; ++r)); do
  k=0
  for bubbly in "$@"; do
    run "$bubbly" "${k}_$r"
    k=$((k + 1))
  done
done
k=0
for bubbly in "$@"; do
  run "$bubbly" "${k}_phases" BUBBLY_GPU_PHASE_TIMES=1
  k=$((k + 1))
done
python3 - "$out" "$rounds" "$@" << 'PY'
import json, os, statistics, sys
out, rounds, binaries = sys.argv[1], int(sys.argv[2]), sys.argv[3:]
def summary(name):
    try:
        with open(os.path.join(out, name + ".json")) as f:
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
    kernels = [s["counters"]["gpu_kernel_seconds"] for s in runs
               if "gpu_kernel_seconds" in s.get("counters", {})]
    if kernels:
        print("   kernels " + ", ".join(f"{t:.3f}" for t in kernels)
              + f" s; median {statistics.median(kernels):.3f} s")
    timed = summary(f"{k}_phases")
    if timed:
        counters = timed.get("counters", {})
        phases = {n: v for n, v in counters.items()
                  if n.startswith("gpu_barrier_") and n.endswith("_cycles_per_step")
                  and "_warp_" not in n}
        if phases:
            print("   cycles a step from barrier to barrier: "
                  + " ".join(f"{n[12:14]}:{v:.0f}" for n, v in sorted(phases.items())))
        # The warps' own work (the cluster layout): the mean, the slowest warp's and which.
        for n in sorted(phases):
            at = f"gpu_barrier_{n[12:14]}_"
            mean = counters.get(at + "warp_mean_cycles_per_step")
            if mean is None:
                continue
            print(f"   {n[12:14]}: warps' mean {mean:.0f}, slowest "
                  f"{counters[at + 'slowest_warp_cycles_per_step']:.0f} (warp "
                  f"{counters[at + 'slowest_warp']:.0f})")
PY
