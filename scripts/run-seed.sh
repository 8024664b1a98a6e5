#!/usr/bin/env bash
# Installs what is missing, builds, runs the seed scene and draws its figures into
# out/<scene>/figures/.
set -euo pipefail
cd "$(dirname "$0")/.."
scripts/install-deps.sh
scripts/build.sh
scene=${1:-cases/liquid_release_1d.toml}
name=$(basename "$scene" .toml)
./build/app/bubbly run "$scene" -o "out/$name"
/usr/bin/python3 scripts/plot_release.py "out/$name"
