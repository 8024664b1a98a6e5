#!/usr/bin/env bash
# The GPU checks and timings of docs/performance.md in one call, on a machine with an NVIDIA GPU,
# from binaries built elsewhere (the test binaries run whole: exit 0 passed, 77 no device):
#   scripts/gpu_bench.sh BIN_DIR OUT_DIR [SEED_T_END]
# BIN_DIR holds bubbly, test_gpu_ode, test_gpu_coupled and test_gpu_sph (build/app and
# build/tests copied into one folder). Writes into OUT_DIR:
#   tests.txt               every GPU test binary, then each under compute-sanitizer memcheck
#   ode_gpu.json            the bubble batch, 1e3 ... 1e7 systems (dopri5, rosenbrock at 1e-6)
#   layer_gpu.json          the coupled step resident on the device, N = 1e3 ... 1e7, with the
#                           copy bandwidth and the memory floor; the ensemble of 1000 layers
#   seed_{cuda,cuda_block,cuda_lie,cpu2,cpuall}.json  the seed scene to SEED_T_END (default
#                           0.2 ms) on the GPU (the default layout, one block; Strang and Lie
#                           splitting), on 2 CPU cores (taskset -c 0,1), on all cores;
#                           seed_cuda_{cluster,block}_timed.json with the phase times
#   ode_cpu1.json           CVODE and dopri5 on one CPU core at 1e-6 in R (the 1000x target)
#   study.csv               cases/studies/seed_tradeoff_gpu.toml: the recommended points on the GPU
#   seed_cuda_10ms.json     the seed scene to 10 ms on the GPU, with what time is left
# Finishes within 9 minutes: each part has a time limit, cut further so that the whole stays
# within 520 s (GPU_BENCH_DEADLINE); a part that runs out says so and the rest goes on.
set -uo pipefail
cd "$(dirname "$0")/.."
bin=$1
out=$2
t_end=${3:-2e-4}
deadline=${GPU_BENCH_DEADLINE:-520}  # seconds for the whole script
mkdir -p "$out"
work=$(mktemp -d)  # the runs' folders; only their summaries go to OUT_DIR
sanitizer=/usr/local/cuda/bin/compute-sanitizer
nvidia-smi --query-gpu=name,driver_version,memory.total --format=csv,noheader | tee "$out/device.txt"
lscpu | grep "Model name" | tee -a "$out/device.txt"
# The seed's 2-core run is pinned to cpu0 and cpu1: two cores, or two threads of one?
echo "threads of cpu0's core: $(cat /sys/devices/system/cpu/cpu0/topology/thread_siblings_list 2> /dev/null), of cpu1's: $(cat /sys/devices/system/cpu/cpu1/topology/thread_siblings_list 2> /dev/null)" | tee -a "$out/device.txt"
git rev-parse --short HEAD 2>/dev/null | tee -a "$out/device.txt"

part() {  # seconds, name, command...
  local limit=$1 name=$2
  shift 2
  local left=$((deadline - SECONDS))
  if [ "$left" -le 5 ]; then
    echo "$name: skipped (the 9-minute budget is spent)"
    return 0
  fi
  [ "$limit" -gt "$left" ] && limit=$left
  local start=$SECONDS
  timeout "$limit" "$@"
  local rc=$?
  echo "$name: exit $rc after $((SECONDS - start)) s$([ $rc = 124 ] && echo " (timed out at $limit s)")" >&2
  return 0
}

{
  for t in test_gpu_ode test_gpu_coupled test_gpu_sph; do
    part 90 "$t" "$bin/$t"
  done
  # memcheck on the kernels, on the shortest cases (the sanitizer slows the kernels down
  # by one to two orders of magnitude).
  part 90 "memcheck test_gpu_ode" "$sanitizer" --tool memcheck --error-exitcode 9 \
    "$bin/test_gpu_ode" "gpu: fixed steps agree with the CPU batch to round-off"
  part 120 "memcheck test_gpu_sph" "$sanitizer" --tool memcheck --error-exitcode 9 \
    "$bin/test_gpu_sph" "gpu sph: backend = cuda runs the resident layer"
  # Verlet, the cooperative grid, the ensemble, the three layouts (Catch's filter splits at
  # commas: wildcards).
  # The three layouts' case takes 71 s under memcheck on an H100 (2026-12-24).
  for t in "60 *Verlet steps*" "60 *cooperative grid*" "60 *ensemble of layers*" \
    "150 *same steps to the bit*"; do
    part "${t%% *}" "memcheck test_gpu_sph ${t#* }" "$sanitizer" --tool memcheck \
      --error-exitcode 9 "$bin/test_gpu_sph" "${t#* }"
  done
} 2>&1 | tee "$out/tests.txt"

part 100 "bench ode" "$bin/bubbly" bench ode \
  --benchmark_filter='(gpu_limits|ode_batch_gpu/(dopri5/rtol:1e-0[69]|rosenbrock/rtol:1e-06))' \
  --benchmark_format=json --benchmark_out="$out/ode_gpu.json" --benchmark_out_format=json |
  grep -E "^(ode_batch_gpu|gpu_limits)" | cut -c1-200
# The CPU side of the 1000x target: CVODE at the rtol that first reaches 1e-6 in R, one core.
part 40 "bench ode cpu" taskset -c 0 "$bin/bubbly" bench ode --systems 300 \
  --benchmark_filter='ode/(cvode/rtol:1e-12|dopri5/rtol:1e-09)/' \
  --benchmark_format=json --benchmark_out="$out/ode_cpu1.json" --benchmark_out_format=json |
  grep -E "^ode/" | cut -c1-200
part 150 "bench layer" "$bin/bubbly" bench layer --benchmark_min_time=0.5 \
  --benchmark_format=json --benchmark_out="$out/layer_gpu.json" --benchmark_out_format=json |
  grep -E "^layer" | cut -c1-200

seed() {  # name, seconds, launcher ("" or a taskset prefix), then extra --set arguments
  local name=$1 limit=$2 launcher=$3
  shift 3
  part "$limit" "seed $name" $launcher "$bin/bubbly" run cases/decompression_1d.toml \
    -o "$work/seed_$name" --set "t_end=$t_end" --set "times=[$t_end]" --quiet "$@"
  cp "$work/seed_$name/summary.json" "$out/seed_$name.json" 2>/dev/null
  echo "seed $name: $(grep -E '"(status|steps|wall_seconds)"' "$out/seed_$name.json" | tr -d '\n ')"
}
seed cuda 60 "" --set backend=cuda
# The layouts side by side (auto is a cluster at the seed's 1000 particles), and where a
# step's time goes in each (gpu/README.md: BUBBLY_GPU_PHASE_TIMES).
seed cuda_block 60 "" --set backend=cuda --set cuda_layout=block
BUBBLY_GPU_PHASE_TIMES=1 seed cuda_cluster_timed 60 "" --set backend=cuda --set cuda_layout=cluster
BUBBLY_GPU_PHASE_TIMES=1 seed cuda_block_timed 60 "" --set backend=cuda --set cuda_layout=block
# One bubble step per step instead of two half steps: the seed's GPU step is bound by them.
seed cuda_lie 60 "" --set backend=cuda --set sph.splitting=lie
seed cpu2 120 "taskset -c 0,1" --set threads=2
seed cpuall 90 "" --set "threads=$(nproc)"
# The points of docs/speed-accuracy.md's recommendations on the GPU (its missing column).
part 90 "study gpu" "$bin/bubbly" study cases/studies/seed_tradeoff_gpu.toml --jobs 1 \
  -o "$work/study_gpu" --no-plot --quiet
cp "$work/study_gpu/"*.csv "$out/" 2>/dev/null
# The seed scene to 10 ms on the GPU with its default output, in what time is left.
part 600 "seed cuda 10 ms" "$bin/bubbly" run cases/decompression_1d.toml -o "$work/seed_10ms" \
  --set backend=cuda --quiet
cp "$work/seed_10ms/summary.json" "$out/seed_cuda_10ms.json" 2>/dev/null
cp "$work/seed_10ms/probes.csv" "$work/seed_10ms/stages.csv" "$out/" 2>/dev/null
echo "seed cuda 10 ms: $(grep -E '"(status|steps|wall_seconds)"' "$out/seed_cuda_10ms.json" | tr -d '\n ')"
