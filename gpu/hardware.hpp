#pragma once
// The two ceilings of the roofline in docs/performance.md, measured on the card rather than
// taken from its data sheet: the FP64 rate of fused multiply-adds and the device-to-device copy
// bandwidth; the two latencies that bound a small scene's step from below, whatever its
// arithmetic: the cluster's barrier and a load that misses L1; and the latencies of the FP64
// operations its arithmetic chains. Host-only header; no CUDA types.
#include <cstddef>

namespace bubbly::gpu {

struct MeasuredRate {
  double per_second;  ///< FLOP/s, or bytes/s (read + written)
  double seconds;     ///< the timed kernel or copy (median of the repeats)
};

/// FP64 FLOP/s of independent FMA chains in every thread of a grid that fills the card
/// (each FMA counted as 2 FLOP): the rate scalar FP64 code such as the bubble step can reach.
MeasuredRate measure_fp64_fma_rate(int device = 0);

/// Bytes per second moved by cudaMemcpy device-to-device of `bytes` (each byte read once and
/// written once: 2 bytes counted), the floor's bandwidth.
MeasuredRate measure_copy_bandwidth(std::size_t bytes, int device = 0);

struct MeasuredLatency {
  double cycles;   ///< SM clock cycles per operation (clock64 of the timing thread)
  double seconds;  ///< per operation: the kernel's time between CUDA events over the count
};

/// The cluster's barrier (barrier.cluster, release and acquire at cluster scope, as the resident
/// layer's phases take it) taken over and over by every thread of one cluster of `blocks` blocks
/// of 128 threads with nothing between: what a phase boundary costs with nothing to wait for.
MeasuredLatency measure_cluster_barrier_latency(int blocks, int device = 0);

/// One thread's chain of dependent loads of global memory (each address read from the last,
/// in a random cycle over `bytes`), cached in L2 only (ld.global.cg): the round trip that a
/// phase's first load waits for after a barrier, whose acquire leaves L1 without the other SMs'
/// writes.
MeasuredLatency measure_dependent_load_latency(std::size_t bytes, int device = 0);

/// The FP64 operations that a bubble stage's right-hand side chains, each timed as one thread's
/// chain in which every operation waits for the last one's result: what one step of the chain
/// costs a latency-bound small scene, whose warps have nothing else to issue.
enum class Fp64Chain {
  fma,         ///< x = fma(x, a, b)
  add,         ///< x = x + a
  reciprocal,  ///< x = b + 1 / x (the division's IEEE path, less one add)
  sqrt,        ///< x = b + sqrt(x)
  exp_log,     ///< x = b + exp(a log x), the power of the closure's gas pressure
  bubble_rhs,  ///< the seed's IKW right-hand side (R'' at R, R'), R fed back by R'' * 1e-40
};
inline constexpr const char* fp64_chain_names[] = {"fma",  "add",     "reciprocal",
                                                   "sqrt", "exp_log", "bubble_rhs"};

/// SM clock cycles per link of the chain `op`, one thread alone on the card.
MeasuredLatency measure_fp64_chain_latency(Fp64Chain op, int device = 0);

/// normal_reciprocal (physics/host_device.hpp) of each of x[0 ... n) as the device computes it,
/// into r: for the tests that hold it to the host's division.
void device_normal_reciprocals(const double* x, double* r, std::size_t n, int device = 0);

/// normal_quotient(a[k], b[k]) for k < n as the device computes it, into q.
void device_normal_quotients(const double* a, const double* b, double* q, std::size_t n,
                             int device = 0);

}  // namespace bubbly::gpu
