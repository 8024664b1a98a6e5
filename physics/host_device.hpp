#pragma once
// Marks a function as callable from host and device code. Physics laws and solver steps are
// written once and compiled by both the host compiler and nvcc; nothing else in physics/ may
// depend on CUDA.
#if defined(__CUDACC__)
#define BUBBLY_HD __host__ __device__
#else
#define BUBBLY_HD
#endif

// Marks a phase of a kernel's time loop (gpu/layer_phases.hpp): inlined into every kernel
// that calls it. Left to itself, nvcc's inliner leaves a large phase out of line once a kernel
// passes its budget; out of line, the phase reads the layer through generic pointers and its
// parameters from memory rather than the constant bank, and the seed's step took 1.13 to 1.32
// times as long (docs/gpu-tuning-log.md, "The out-of-line phases"). The host compiler keeps its
// own judgement.
#if defined(__CUDA_ARCH__)
#define BUBBLY_INLINED_IN_KERNEL __forceinline__
#else
#define BUBBLY_INLINED_IN_KERNEL inline
#endif

// Loop pragmas for code both compilers take. BUBBLY_ROLLED_ON_DEVICE: the device compiler
// keeps the loop rolled (one copy of its body in the kernel: fewer instructions to fetch) and
// the host's unrolls it (constant indices fold). BUBBLY_UNROLLED: unrolled by both (its index
// picks registers).
#if defined(__CUDA_ARCH__)
#define BUBBLY_ROLLED_ON_DEVICE _Pragma("unroll 1")
#define BUBBLY_UNROLLED _Pragma("unroll")
#elif defined(__CUDACC__)
// nvcc's host pass: its front end knows no GCC pragma and GCC no CUDA one; its host code
// (the device's emulation) is left to the host compiler.
#define BUBBLY_ROLLED_ON_DEVICE
#define BUBBLY_UNROLLED
#elif defined(__clang__)
#define BUBBLY_ROLLED_ON_DEVICE _Pragma("unroll")
#define BUBBLY_UNROLLED _Pragma("unroll")
#elif defined(__GNUC__)
#define BUBBLY_ROLLED_ON_DEVICE _Pragma("GCC unroll 8")
#define BUBBLY_UNROLLED _Pragma("GCC unroll 8")
#else
#define BUBBLY_ROLLED_ON_DEVICE
#define BUBBLY_UNROLLED
#endif

namespace bubbly {

#if defined(__CUDA_ARCH__)
namespace detail {
/// The device's 1 / x from the hardware's approximation (its high word) with `low_word` for the
/// start's low word, one Newton step with the cubic term (r1 within an ulp), and one with the
/// exact residual 1 - x r1, whose fused correction rounds to nearest. The start's low word is
/// the one nvcc's own fast path takes: its last places decide ties (normal_reciprocal,
/// normal_quotient).
__device__ inline double reciprocal_from_start(double x, int low_word) {
  double r0;
  asm("rcp.approx.ftz.f64 %0, %1;" : "=d"(r0) : "d"(x));
  r0 = __hiloint2double(__double2hiint(r0), low_word);
  double e = __fma_rn(-x, r0, 1.0);
  e = __fma_rn(e, e, e);
  const double r1 = __fma_rn(r0, e, r0);
  return __fma_rn(r1, __fma_rn(-x, r1, 1.0), r1);
}
}  // namespace detail
#endif

/// 1 / x, correctly rounded, for x finite with |x| in [2^-1022, 2^1022) (its reciprocal
/// normal); the caller guarantees the range (a bubble's radius, 1 - K at an admissible state).
/// On the host, the division. On the device, the fast path of the division as nvcc compiles it
/// for sm_90, without its test of the range and the branch to its slow path: the hardware's
/// approximation (about 23 bits) with the fast path's own low word, one Newton step with the
/// cubic term, and one with the residual 1 - x r1, whose fused correction rounds to nearest
/// (P. Markstein, IBM J. Res. Dev. 34 (1990) 111; J.-M. Muller et al., Handbook of
/// Floating-Point Arithmetic, 2nd ed., 2018, ch. 4). The device's divisions are each a region
/// of their own that the compiler does not overlap with the next, so a right-hand side with two
/// of them waited for both in turn (docs/gpu-tuning-log.md). tests/test_gpu_ode.cpp holds it
/// to the host's division, to the bit, over the range (on an H200, 5e7 random doubles of every
/// exponent: each one below 2^1022 agreed; above it, where 1/x is subnormal, none did).
BUBBLY_HD inline double normal_reciprocal(double x) {
#if defined(__CUDA_ARCH__)
  // The fast path's own start: for the low word x's high word offset by 0x300402. With a zero
  // low word instead, one mantissa pattern at every exponent rounded the other way (the device
  // test's patterns, on an H200).
  return detail::reciprocal_from_start(x, __double2hiint(x) + 0x300402);
#else
  return 1.0 / x;
#endif
}

/// a / b, correctly rounded, for a = 0 or |a| in [2^-500, 2^500], and |b| in [2^-500, 2^500]
/// (the quotient normal), which the callers' values lie well within (densities, radii,
/// pressures, sound speeds, steps); on the host, the division. On the device, the division's
/// fast path as nvcc compiles it for sm_90 without its range tests and slow path (the
/// reciprocal of b as normal_reciprocal takes it, from the start nvcc's division takes, low
/// word 1; the quotient; one correction by the exact residual a - q b): what normal_reciprocal
/// does for 1 / x, for the divisions on a device phase's path. tests/test_gpu_ode.cpp holds
/// it to the host's division, to the bit, over the range.
BUBBLY_HD inline double normal_quotient(double a, double b) {
#if defined(__CUDA_ARCH__)
  const double r2 = detail::reciprocal_from_start(b, 1);  // nvcc's division starts so
  const double q0 = __dmul_rn(a, r2);
  return __fma_rn(r2, __fma_rn(q0, -b, a), q0);
#else
  return a / b;
#endif
}

}  // namespace bubbly
