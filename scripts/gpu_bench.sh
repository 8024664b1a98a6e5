#!/usr/bin/env bash
# The GPU checks and timings of docs/performance.md, run on a machine with an NVIDIA GPU from
# binaries built elsewhere (the test binaries run whole: exit 0 passed, 77 no device):
#   scripts/gpu_bench.sh BIN_DIR OUT_DIR [SEED_T_END]
# BIN_DIR holds bubbly, test_gpu_ode and test_gpu_coupled. Writes OUT_DIR/ode_gpu.json (the
# bubble batch, 1e3 ... 1e7 systems) and OUT_DIR/seed_{cuda,cpu2,cpuall}.json (the seed scene
# to SEED_T_END, default 1 ms: the bubble step on the GPU; 2 CPU cores; all CPU cores).
set -uo pipefail
cd "$(dirname "$0")/.."
bin=$1
out=$2
t_end=${3:-1e-3}
mkdir -p "$out"
nvidia-smi --query-gpu=name,driver_version,memory.total --format=csv,noheader
lscpu | grep "Model name"
"$bin/test_gpu_ode"
echo "test_gpu_ode: exit $?"
"$bin/test_gpu_coupled"
echo "test_gpu_coupled: exit $?"
"$bin/bubbly" bench ode --benchmark_filter='ode_batch_gpu/(dopri5|rosenbrock)/rtol:1e-06' \
  --benchmark_format=json --benchmark_out="$out/ode_gpu.json" --benchmark_out_format=json |
  grep -E "^ode_batch_gpu" | cut -c1-160
seed() {  # name, launcher ("" or a taskset prefix), then extra --set arguments
  local name=$1 launcher=$2
  shift 2
  $launcher "$bin/bubbly" run cases/decompression_1d.toml -o "$out/seed_$name" \
    --set "t_end=$t_end" --set 'times=[1e-5,1e-4]' --quiet "$@"
  cp "$out/seed_$name/summary.json" "$out/seed_$name.json"
  echo "seed $name: $(grep -E '"(status|steps|wall_seconds)"' "$out/seed_$name.json" | tr -d '\n ')"
}
seed cuda "" --set backend=cuda
seed cpu2 "taskset -c 0,1" --set threads=2
seed cpuall "" --set "threads=$(nproc)"
