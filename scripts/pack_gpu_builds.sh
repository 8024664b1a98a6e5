#!/usr/bin/env bash
# Builds commits for a machine with an NVIDIA GPU that lacks this one's libraries, and packs them:
#   scripts/pack_gpu_builds.sh OUT_DIR NAME=REV [NAME=REV ...]
# Every REV is built alike in one build folder (Release, SASS only for sm_90, -lineinfo, which
# changes no machine code), from a git worktree of this repository: BUILD (default
# /tmp/bubbly-gpu-pack/build) and SRC (default /tmp/bubbly-gpu-pack/src, made if missing). The
# targets are TARGETS (default "bubbly test_gpu_sph"; the first one's libraries are packed).
# Writes into OUT_DIR:
#   NAME.tar.xz   the folder NAME/ with the stripped binaries of REV
#   lib.tar.xz    the shared libraries the first binary needs, less the C and C++ runtimes
#                 (found on any glibc 2.39 machine), so that it runs without SUNDIALS or toml++
# On the GPU machine, from the repository root (the scenes and scripts are the tree's):
#   mkdir -p /opt/blib && tar -C /opt/blib -xJf OUT_DIR/lib.tar.xz
#   tar -xJf OUT_DIR/NAME.tar.xz && LD_LIBRARY_PATH=/opt/blib NAME/bubbly run ...
# then, for example, scripts/gpu_ab.sh to time builds side by side. The binaries are stripped;
# xz -9e makes each about 10 MB.
set -euo pipefail
[ $# -ge 2 ] || { sed -n 2,3p "$0" >&2; exit 2; }
out=$(mkdir -p "$1" && readlink -f "$1")
shift
repo=$(git -C "$(dirname "$0")/.." rev-parse --show-toplevel)
work=/tmp/bubbly-gpu-pack
src=${SRC:-$work/src}
build=${BUILD:-$work/build}
targets=${TARGETS:-bubbly test_gpu_sph}
if [ ! -e "$src/.git" ]; then
  git -C "$repo" worktree add --detach "$src" HEAD
fi
if [ ! -f "$build/CMakeCache.txt" ]; then
  cmake -S "$src" -B "$build" -DCMAKE_BUILD_TYPE=Release -DCMAKE_CUDA_ARCHITECTURES=90-real \
    -DCMAKE_CUDA_FLAGS=-lineinfo > /dev/null
fi
libs_packed=no
for pair in "$@"; do
  name=${pair%%=*}
  rev=${pair#*=}
  if [ -z "$name" ] || [ "$name" = "$pair" ]; then
    echo "expected NAME=REV, got '$pair'" >&2
    exit 2
  fi
  git -C "$src" checkout --quiet --detach "$rev"
  echo "$name: $(git -C "$src" log --oneline -1 | cut -c1-80)"
  # shellcheck disable=SC2086  # the targets are a list
  cmake --build "$build" -j "$(nproc)" --target $targets > "$out/$name.build.log" 2>&1 ||
    { echo "$name: the build failed, see $out/$name.build.log" >&2; exit 1; }
  stage=$(mktemp -d)
  mkdir "$stage/$name"
  for t in $targets; do
    bin=$(find "$build" -type f -name "$t" -perm -u+x | head -1)
    [ -n "$bin" ] || { echo "$name: no binary for target $t" >&2; exit 1; }
    cp "$bin" "$stage/$name/"
  done
  strip "$stage/$name"/*
  XZ_OPT=-9e tar -C "$stage" -cJf "$out/$name.tar.xz" "$name"
  if [ "$libs_packed" = no ]; then
    libs=$(mktemp -d)
    ldd "$stage/$name/${targets%% *}" | awk '$2 == "=>" && $3 ~ /^\// {print $3}' |
      grep -v -E '/(libc|libm|libstdc\+\+|libgcc_s|ld-linux[^/]*)\.so' |
      while read -r lib; do cp -L "$lib" "$libs/"; done
    XZ_OPT=-9e tar -C "$libs" -cJf "$out/lib.tar.xz" .
    rm -rf "$libs"
    libs_packed=yes
  fi
  rm -rf "$stage"
done
du -b "$out"/*.tar.xz
echo "a device call carries at most 64 MiB with the tree: $(du -cb "$out"/*.tar.xz | tail -1 | cut -f1) bytes here"
