#!/usr/bin/env bash
# FP64 arithmetic instructions of one right-hand side of the seed's bubble (IkwParticleSystem::rhs)
# in the PTX nvcc makes of it for sm_90: the count behind the FP64 roofline of
# docs/performance.md. No GPU needed. The count is static, over every branch (the special
# cases of pow included), so it bounds what one evaluation executes from above.
#   scripts/rhs_fp64_count.sh            # prints the counts
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
nvcc=${NVCC:-/usr/local/cuda/bin/nvcc}
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
cat > "$work/rhs.cu" <<'CU'
#include "physics/ikw_particle.hpp"
__global__ void one_rhs(const bubbly::IkwParticleSystem* s, const double* y, double* f) {
  s->rhs(0.0, y, f);
}
// The gas pressure by the power alone, and folded_gas_pressure: the series about the step's
// first radius with the power as its fallback, so the series' own path is the difference.
__global__ void gas_by_power(const bubbly::IkwParticleSystem* s, const double* R, double* p) {
  *p = s->power_gas_pressure(*R);
}
__global__ void gas_folded(const bubbly::IkwParticleSystem* s, const double* R, double* p) {
  *p = s->folded_gas_pressure(*R);
}
CU
"$nvcc" -std=c++20 -arch=sm_90 -O3 -ptx -I"$root" "$work/rhs.cu" -o "$work/rhs.ptx"
# Arithmetic f64 instructions (not moves, loads, stores, compares, selects or conversions)
# between the opening line of a function matching $1 and its closing brace.
count() {
  awk -v start="$1" '$0 ~ start {on = 1} on && /^}/ {on = 0} on' "$work/rhs.ptx" |
    grep -oE '^\s*[a-z]+(\.[a-z0-9]+)*\.f64' | sed 's/^\s*//' |
    grep -vcE '^(mov|ld|st|setp|selp|cvt)'
}
body=$(count '^\.visible \.entry.*one_rhs')
pow=$(count '^\.func .*__internal_accurate_pow\(')
calls=$(awk '/^\.visible \.entry.*one_rhs/ {on = 1} on && /^}/ {on = 0} on' "$work/rhs.ptx" |
  grep -c 'call.uni' || true)
fmas() {
  awk -v start="$1" '$0 ~ start {on = 1} on && /^}/ {on = 0} on' "$work/rhs.ptx" |
    grep -cE '^\s*fma\.rn\.f64' || true
}
fma=$(($(fmas '^\.visible \.entry.*one_rhs') + calls * $(fmas '^\.func .*__internal_accurate_pow\(')))
echo "rhs body: $body FP64 instructions; pow (called $calls time(s)): $pow; one rhs: $((body + calls * pow)); FMAs among them: $fma"
power=$(count '^\.visible \.entry.*gas_by_power')
folded=$(count '^\.visible \.entry.*gas_folded')
echo "gas pressure by the power: $power; folded (series, power as fallback): $folded; the series' path: $((folded - power))"
