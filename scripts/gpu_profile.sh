#!/usr/bin/env bash
# On a machine with an NVIDIA GPU and Nsight Compute: the profile of the cluster's run kernel
# behind docs/performance.md ("What the kernel waits for"), from a bubbly built here with
#   cmake -S . -B build-dev -DCMAKE_CUDA_FLAGS=-lineinfo
# (line information changes no machine code). Profiles the seed scene's second launch (t from
# 1 to 2 us), all sections, and exports the metrics and the per-instruction counters:
#   scripts/gpu_profile.sh BUBBLY OUT_DIR      then, anywhere:   scripts/ncu_stalls.py OUT_DIR
set -euo pipefail
bubbly=$1
out=$2
mkdir -p "$out"
ncu=$(command -v ncu || echo /usr/local/cuda/bin/ncu)
work=$(mktemp -d)
"$ncu" --clock-control none -k regex:run_layer_cluster_kernel --launch-skip 1 --launch-count 1 \
  --set full --import-source yes -o "$out/profile" \
  "$bubbly" run "$(dirname "$0")/../cases/decompression_1d.toml" --set t_end=2e-4 \
  --set 'times=[1.9e-4,2e-4]' --quiet --set backend=cuda -o "$work/run"
"$ncu" -i "$out/profile.ncu-rep" --page raw --csv > "$out/raw.csv"
"$ncu" -i "$out/profile.ncu-rep" --page source --csv --print-source sass > "$out/sass.csv"
