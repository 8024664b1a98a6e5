#!/usr/bin/env bash
# On a machine with an NVIDIA GPU and Nsight Compute: the profiles behind docs/performance.md,
# from a bubbly built here with
#   cmake -S . -B build-dev -DCMAKE_CUDA_FLAGS=-lineinfo
# (line information changes no machine code). All sections, the metrics exported as raw.csv:
#   scripts/gpu_profile.sh BUBBLY OUT_DIR          the seed scene's second launch of the
#                                                  cluster's run kernel (t from 1 to 2 us), with
#                                                  the per-instruction counters (sass.csv), for
#                                                  scripts/ncu_stalls.py OUT_DIR
#   scripts/gpu_profile.sh BUBBLY OUT_DIR large    the seed layer stretched to 1e6 particles
#                                                  (50 m at the seed's spacing), the grid's run
#                                                  kernel from the release to 30 ns, for
#                                                  scripts/ncu_fp64.py OUT_DIR
set -euo pipefail
bubbly=$1
out=$2
what=${3:-seed}
mkdir -p "$out"
ncu=$(command -v ncu || echo /usr/local/cuda/bin/ncu)
scene="$(dirname "$0")/../cases/decompression_1d.toml"
work=$(mktemp -d)
if [ "$what" = large ]; then
  "$ncu" --clock-control none -k regex:run_layer_grid_kernel --launch-count 1 --set full \
    -o "$out/profile" "$bubbly" run "$scene" --set sph.length=50 --set 'sph.probes=[0]' \
    --set t_end=3e-8 --set dt_out=3e-8 --set 'times=[3e-8]' --quiet --set backend=cuda \
    -o "$work/run"
  cp "$work/run/summary.json" "$out/summary.json"
else
  "$ncu" --clock-control none -k regex:run_layer_cluster_kernel --launch-skip 1 --launch-count 1 \
    --set full --import-source yes -o "$out/profile" \
    "$bubbly" run "$scene" --set t_end=2e-4 \
    --set 'times=[1.9e-4,2e-4]' --quiet --set backend=cuda -o "$work/run"
  "$ncu" -i "$out/profile.ncu-rep" --page source --csv --print-source sass > "$out/sass.csv"
fi
"$ncu" -i "$out/profile.ncu-rep" --page raw --csv > "$out/raw.csv"
