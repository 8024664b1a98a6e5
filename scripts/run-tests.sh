#!/usr/bin/env bash
# Installs what is missing, builds, and runs the whole test suite (GPU tests report
# themselves skipped where there is no GPU).
set -euo pipefail
cd "$(dirname "$0")/.."
scripts/install-deps.sh
scripts/build.sh
cd build
ctest --output-on-failure -j"$(nproc 2>/dev/null || echo 2)" "$@"
