#!/usr/bin/env bash
# The functions each cluster run kernel calls out of line, from the PTX of gpu/layer_kernels.cu
# (nvcc -O3 for compute_90, the build's include paths; about 2 minutes on 2 cores):
#   scripts/kernel_calls.sh [SOURCE_TREE]      (default: this checkout)
# A kernel that calls layer_predict or layer_run_to reads the layer through generic pointers
# (docs/gpu-tuning-log.md, "The out-of-line phases"); the device counters' tick_timed and
# offer_work and the accurate pow are out of line by design.
set -euo pipefail
src=$(readlink -f "${1:-$(dirname "$0")/..}")
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
nvcc=${NVCC:-/usr/local/cuda/bin/nvcc}
"$nvcc" -I/usr/local/cuda/targets/x86_64-linux/include -I"$src" -isystem=/usr/include/eigen3 -O3 \
  -DNDEBUG --generate-code=arch=compute_90,code=[compute_90] -std=c++20 -x cu -ptx \
  "$src/gpu/layer_kernels.cu" -o "$work/layer_kernels.ptx"
python3 - "$work/layer_kernels.ptx" <<'PY'
import collections, re, sys
text = open(sys.argv[1]).read()
for part in re.split(r"\n(?=\.(?:visible|weak|extern)?\s*\.?(?:entry|func))", text):
    entry = re.search(r"\.entry\s+(\S+)\(", part)
    if not entry or "run_layer_cluster" not in entry.group(1):
        continue
    name = entry.group(1)
    method = next(m for m in ("Dopri5", "Rosenbrock", "Rk4") if m in name)
    fma = "fma" if "FusedMultiplyAdd" in name else "no fma"
    calls = collections.Counter(re.findall(r"call(?:\.uni)?\s*(?:\([^)]*\),\s*)?\s*(\w+)", part))
    short = lambda f: re.sub(r"^_ZN6bubbly3gpu\d+", "", f)[:40]
    called = ", ".join(short(f) + " x" + str(n) for f, n in sorted(calls.items()) if f != "seq")
    print(f"{method:10} {fma:6} {part.count(chr(10)):6} PTX lines; calls: {called}")
PY
