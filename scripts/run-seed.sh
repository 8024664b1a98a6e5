#!/usr/bin/env bash
# Installs what is missing, builds, runs the seed scene (or the scene given) and draws its
# figures into out/<scene>/figures/.
set -euo pipefail
cd "$(dirname "$0")/.."
scripts/install-deps.sh
scripts/build.sh
scene=${1:-cases/decompression_1d.toml}
name=$(basename "$scene" .toml)
status=0
./build/app/bubbly run "$scene" -o "out/$name" || status=$?
# A run stopped by a failed particle (exit 3) keeps its snapshots: draw what it has.
if [ "$status" -eq 0 ] || [ "$status" -eq 3 ]; then
  case "$name" in
    liquid_release*) /usr/bin/python3 scripts/plot_release.py "out/$name" ;;
    *) /usr/bin/python3 scripts/plot_seed.py "out/$name" 2 ;;
  esac
fi
exit "$status"
