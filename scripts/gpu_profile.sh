#!/usr/bin/env bash
# On a machine with an NVIDIA GPU and Nsight Compute: the profiles behind docs/performance.md
# and docs/gpu-tuning-log.md, from a bubbly built here with
#   cmake -S . -B build-dev -DCMAKE_CUDA_FLAGS=-lineinfo
# (line information changes no machine code). All sections, the metrics exported as raw.csv:
#   scripts/gpu_profile.sh BUBBLY OUT_DIR          the seed scene's second launch of the
#                                                  cluster's run kernel (t from 1 to 2 us), with
#                                                  the per-instruction counters (sass.csv), for
#                                                  scripts/ncu_stalls.py OUT_DIR and
#                                                  scripts/ncu_lines.py
#   scripts/gpu_profile.sh BUBBLY OUT_DIR seed K   the same for launch K + 1 (t from K to
#                                                  K + 1 us: K = 150 has foam and stage 3)
#   scripts/gpu_profile.sh BUBBLY OUT_DIR large    the seed layer stretched to 1e6 particles
#                                                  (50 m at the seed's spacing), the grid's run
#                                                  kernel from the release to 30 ns, for
#                                                  scripts/ncu_fp64.py OUT_DIR
set -euo pipefail
# Absolute: the disassembly below is taken from another folder.
bubbly=$(readlink -f "$1")
out=$2
what=${3:-seed}
skip=${4:-1}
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
  "$ncu" --clock-control none -k regex:run_layer_cluster_kernel --launch-skip "$skip" --launch-count 1 \
    --set full --import-source yes -o "$out/profile" \
    "$bubbly" run "$scene" --set t_end=2e-4 \
    --set 'times=[1.9e-4,2e-4]' --quiet --set backend=cuda -o "$work/run"
  "$ncu" -i "$out/profile.ncu-rep" --page source --csv --print-source sass > "$out/sass.csv"
  # The profiled kernel's code with its line information, for scripts/ncu_lines.py.
  tools=$(dirname "$ncu")
  cuobjdump=$(command -v cuobjdump || echo "$tools/cuobjdump")
  nvdisasm=$(command -v nvdisasm || echo "$tools/nvdisasm")
  if [ -x "$cuobjdump" ] && [ -x "$nvdisasm" ]; then
    (cd "$work" && "$cuobjdump" -xelf all "$bubbly" > /dev/null)
    for cubin in "$work"/*.cubin; do "$nvdisasm" -gi -c "$cubin"; done |
      python3 "$(dirname "$0")/ncu_lines.py" --extract run_layer_cluster_kernel \
        16FusedMultiplyAdd 6Dopri5 > "$out/kernel_sass.txt"
  fi
fi
"$ncu" -i "$out/profile.ncu-rep" --page raw --csv > "$out/raw.csv"
