#!/usr/bin/env bash
# Runs the seed scene to 30 us with both solvers, SPH (cases/decompression_1d.toml) and the
# Lagrangian grid (cases/decompression_1d_grid.toml), at the same resolutions (L/N: N particles,
# N cells), into OUT (default out/compare_grid_sph), then compares them with
# scripts/compare_grid_sph.py (docs/grid-solver.md).
#   scripts/compare_grid_sph.sh [OUT] [N ...]        (default N: 500 1000 2000 4000)
# GRID_SET="table.key=value ..." adds --set options to the grid runs (e.g. grid.q_linear=0.1).
set -euo pipefail
cd "$(dirname "$0")/.."
out=${1:-out/compare_grid_sph}
shift || true
resolutions=${*:-500 1000 2000 4000}
times="times=[1e-5,2e-5,3e-5]"
for n in $resolutions; do
  ./build/app/bubbly run cases/decompression_1d.toml -q -o "$out/sph_$n" --set t_end=3e-5 \
    --set "$times" --set sph.spacing="$(/usr/bin/python3 -c "print(0.05/$n)")" \
    --set "sph.probes=[0]"
  ./build/app/bubbly run cases/decompression_1d_grid.toml -q -o "$out/grid_$n" --set t_end=3e-5 \
    --set "$times" --set grid.cells="$n" --set "grid.probes=[0]" \
    ${GRID_SET:+$(printf -- '--set %s ' $GRID_SET)}
done
/usr/bin/python3 scripts/compare_grid_sph.py "$out"
