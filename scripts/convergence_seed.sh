#!/usr/bin/env bash
# Runs the seed scene to 100 us at four spacings (L/500 ... L/4000) into OUT (default
# out/convergence) for scripts/convergence_seed.py: does the default spacing give figures 1-4
# that no longer change?
set -euo pipefail
cd "$(dirname "$0")/.."
out=${1:-out/convergence}
for n in 500 1000 2000 4000; do
  ./build/app/bubbly run cases/decompression_1d.toml -q -o "$out/L$n" \
    --set sph.spacing=$(/usr/bin/python3 -c "print(0.05/$n)") --set t_end=1e-4 \
    --set "times=[1e-5,1e-4]" --set "sph.probes=[0]"
done
