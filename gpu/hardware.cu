#include <cooperative_groups.h>
#include <cuda_runtime.h>

#include <algorithm>
#include <cstdint>
#include <random>
#include <stdexcept>
#include <string>
#include <vector>

#include "gpu/cluster_launch.cuh"
#include "gpu/cuda_error.cuh"
#include "gpu/hardware.hpp"
#include "physics/ikw_particle.hpp"

namespace bubbly::gpu {

namespace {

void check(cudaError_t e, const char* what) {
  throw_on_cuda_error(e, "the hardware measurement", what);
}

constexpr int fma_chains = 8;         // independent chains per thread hide the FMA latency
constexpr int fma_iterations = 4096;  // per chain

__global__ void fp64_fma_chains(double* out, double a, double b) {
  double x[fma_chains];
  for (int c = 0; c < fma_chains; ++c) x[c] = threadIdx.x + c;
  for (int i = 0; i < fma_iterations; ++i)
#pragma unroll
    for (int c = 0; c < fma_chains; ++c) x[c] = fma(x[c], a, b);
  double s = 0.0;
  for (int c = 0; c < fma_chains; ++c) s += x[c];
  // Written only when impossible in practice, so the chains are not optimised away.
  if (s == -1.0) out[blockIdx.x * blockDim.x + threadIdx.x] = s;
}

constexpr int barrier_repeats = 20000;
constexpr int barrier_threads = 128;  // the resident layer's cluster blocks

__global__ void cluster_barriers(long long* cycles) {
  const auto cluster = cooperative_groups::this_cluster();
  cluster.sync();
  const long long start = clock64();
  for (int k = 0; k < barrier_repeats; ++k) cluster.sync();
  const long long end = clock64();
  if (blockIdx.x == 0 && threadIdx.x == 0) *cycles = end - start;
}

constexpr int load_repeats = 20000;

__global__ void dependent_loads(const std::uint64_t* next, long long* cycles, std::uint64_t* out) {
  std::uint64_t k = 0;
  k = __ldcg(next + k);  // the first touch, not timed
  const long long start = clock64();
  for (int r = 0; r < load_repeats; ++r) k = __ldcg(next + k);
  const long long end = clock64();
  *cycles = end - start;
  *out = k;  // the chain's end, so that it is not optimised away
}

constexpr int chain_links = 4096;

/// One thread's chain of `op`; a, b keep each link's value in a range where it stays normal.
template <Fp64Chain op>
__global__ void fp64_chain(IkwParticleSystem medium, double a, double b, long long* cycles,
                           double* out) {
  double x = out[0];  // read at run time, so that nothing folds
  const double R0 = medium.gas.R0;
  const long long start = clock64();
  for (int k = 0; k < chain_links; ++k) {
    if constexpr (op == Fp64Chain::fma) x = fma(x, a, b);
    if constexpr (op == Fp64Chain::add) x = x + a;
    if constexpr (op == Fp64Chain::reciprocal) x = b + 1.0 / x;
    if constexpr (op == Fp64Chain::sqrt) x = b + sqrt(x);
    if constexpr (op == Fp64Chain::exp_log) x = b + exp(a * log(x));
    if constexpr (op == Fp64Chain::bubble_rhs) {
      // R stays R0 to the bit (1e-40 R'' is far below its last place), but waits for R''.
      const double y[2] = {fma(x, 1e-40, R0), fma(x, 1e-40, 0.0)};
      double f[2];
      medium.rhs(0.0, y, f);
      x = f[1];
    }
  }
  const long long end = clock64();
  *cycles = end - start;
  out[1] = x;  // the chain's end, so that it is not optimised away
}

template <Fp64Chain op>
double run_fp64_chain(const IkwParticleSystem& medium, long long* cycles, double* out) {
  // a, b and the start (out[0], 1.5) hold every chain's values near 1 or 2.
  const double a = op == Fp64Chain::fma ? 0.5 : op == Fp64Chain::add ? 1e-300 : -0.5;
  const double b = 1.0;
  return median_seconds(9, [&] { fp64_chain<op><<<1, 1>>>(medium, a, b, cycles, out); });
}

/// normal_quotient(a[i], b[i]), or normal_reciprocal(b[i]) where a is null.
__global__ void normal_divisions(const double* a, const double* b, double* q, std::size_t n) {
  const std::size_t i = blockIdx.x * static_cast<std::size_t>(blockDim.x) + threadIdx.x;
  if (i < n) q[i] = a ? normal_quotient(a[i], b[i]) : normal_reciprocal(b[i]);
}

/// Median of the timings of `repeats` runs of `launch` between CUDA events.
template <class Launch>
double median_seconds(int repeats, Launch launch) {
  cudaEvent_t start, stop;
  check(cudaEventCreate(&start), "cudaEventCreate");
  check(cudaEventCreate(&stop), "cudaEventCreate");
  launch();  // warm-up
  check(cudaDeviceSynchronize(), "warm-up");
  std::vector<double> t;
  for (int r = 0; r < repeats; ++r) {
    check(cudaEventRecord(start), "cudaEventRecord");
    launch();
    check(cudaEventRecord(stop), "cudaEventRecord");
    check(cudaEventSynchronize(stop), "cudaEventSynchronize");
    float ms = 0.0f;
    check(cudaEventElapsedTime(&ms, start, stop), "cudaEventElapsedTime");
    t.push_back(1e-3 * ms);
  }
  cudaEventDestroy(start);
  cudaEventDestroy(stop);
  std::sort(t.begin(), t.end());
  return t[t.size() / 2];
}

}  // namespace

MeasuredRate measure_fp64_fma_rate(int device) {
  check(cudaSetDevice(device), "cudaSetDevice");
  cudaDeviceProp p{};
  check(cudaGetDeviceProperties(&p, device), "cudaGetDeviceProperties");
  const int threads = 256;
  const int blocks = p.multiProcessorCount * 16;  // several waves' worth on every SM
  double* out = nullptr;
  check(cudaMalloc(&out, sizeof(double) * static_cast<std::size_t>(threads) * blocks),
        "cudaMalloc");
  const double s =
      median_seconds(9, [&] { fp64_fma_chains<<<blocks, threads>>>(out, 0.999999, 1e-7); });
  check(cudaGetLastError(), "fp64_fma_chains");
  cudaFree(out);
  const double flop = 2.0 * fma_chains * fma_iterations * static_cast<double>(threads) * blocks;
  return {flop / s, s};
}

MeasuredLatency measure_cluster_barrier_latency(int blocks, int device) {
  check(cudaSetDevice(device), "cudaSetDevice");
  long long* cycles = nullptr;
  check(cudaMalloc(&cycles, sizeof(long long)), "cudaMalloc");
  const detail::ClusterShape shape{static_cast<unsigned>(blocks), barrier_threads};
  const double s = median_seconds(9, [&] {
    check(detail::launch_as_cluster(cluster_barriers, shape, cycles), "cluster_barriers");
  });
  check(cudaDeviceSynchronize(), "cluster_barriers");
  long long c = 0;
  check(cudaMemcpy(&c, cycles, sizeof c, cudaMemcpyDeviceToHost), "cudaMemcpy");
  cudaFree(cycles);
  return {static_cast<double>(c) / barrier_repeats, s / barrier_repeats};
}

MeasuredLatency measure_dependent_load_latency(std::size_t bytes, int device) {
  check(cudaSetDevice(device), "cudaSetDevice");
  const std::size_t n = bytes / sizeof(std::uint64_t);
  // One random cycle through every word (Sattolo's shuffle): each load's address is the last
  // load's value, and no stride for a prefetcher to follow.
  std::vector<std::uint64_t> next(n);
  for (std::size_t i = 0; i < n; ++i) next[i] = i;
  std::mt19937_64 random(12345);
  for (std::size_t i = n - 1; i > 0; --i) {
    std::uniform_int_distribution<std::size_t> pick(0, i - 1);
    std::swap(next[i], next[pick(random)]);
  }
  std::uint64_t *table = nullptr, *out = nullptr;
  long long* cycles = nullptr;
  check(cudaMalloc(&table, n * sizeof(std::uint64_t)), "cudaMalloc");
  check(cudaMalloc(&out, sizeof(std::uint64_t)), "cudaMalloc");
  check(cudaMalloc(&cycles, sizeof(long long)), "cudaMalloc");
  check(cudaMemcpy(table, next.data(), n * sizeof(std::uint64_t), cudaMemcpyHostToDevice),
        "cudaMemcpy");
  const double s = median_seconds(9, [&] { dependent_loads<<<1, 1>>>(table, cycles, out); });
  check(cudaGetLastError(), "dependent_loads");
  long long c = 0;
  check(cudaMemcpy(&c, cycles, sizeof c, cudaMemcpyDeviceToHost), "cudaMemcpy");
  cudaFree(table);
  cudaFree(out);
  cudaFree(cycles);
  return {static_cast<double>(c) / load_repeats, s / load_repeats};
}

MeasuredLatency measure_fp64_chain_latency(Fp64Chain op, int device) {
  check(cudaSetDevice(device), "cudaSetDevice");
  IkwParams params;
  // The seed's medium about R0: the right-hand side takes the series, as a bubble stage does.
  const IkwParticleSystem medium =
      IkwParticleSystem::make(params, ikw_initial_density(params)).about(params.R0);
  long long* cycles = nullptr;
  double* out = nullptr;
  check(cudaMalloc(&cycles, sizeof(long long)), "cudaMalloc");
  check(cudaMalloc(&out, 2 * sizeof(double)), "cudaMalloc");
  const double start[2] = {1.5, 0.0};
  check(cudaMemcpy(out, start, sizeof start, cudaMemcpyHostToDevice), "cudaMemcpy");
  double s = 0.0;
  switch (op) {
    case Fp64Chain::fma:
      s = run_fp64_chain<Fp64Chain::fma>(medium, cycles, out);
      break;
    case Fp64Chain::add:
      s = run_fp64_chain<Fp64Chain::add>(medium, cycles, out);
      break;
    case Fp64Chain::reciprocal:
      s = run_fp64_chain<Fp64Chain::reciprocal>(medium, cycles, out);
      break;
    case Fp64Chain::sqrt:
      s = run_fp64_chain<Fp64Chain::sqrt>(medium, cycles, out);
      break;
    case Fp64Chain::exp_log:
      s = run_fp64_chain<Fp64Chain::exp_log>(medium, cycles, out);
      break;
    case Fp64Chain::bubble_rhs:
      s = run_fp64_chain<Fp64Chain::bubble_rhs>(medium, cycles, out);
      break;
  }
  check(cudaGetLastError(), "fp64_chain");
  long long c = 0;
  check(cudaMemcpy(&c, cycles, sizeof c, cudaMemcpyDeviceToHost), "cudaMemcpy");
  cudaFree(cycles);
  cudaFree(out);
  return {static_cast<double>(c) / chain_links, s / chain_links};
}

namespace {

/// The device's normal_divisions of host arrays a (or none) and b into q.
void device_divisions(const double* a, const double* b, double* q, std::size_t n, int device) {
  check(cudaSetDevice(device), "cudaSetDevice");
  const std::size_t bytes = n * sizeof(double);
  double *da = nullptr, *db = nullptr, *dq = nullptr;
  if (a) check(cudaMalloc(&da, bytes), "cudaMalloc");
  check(cudaMalloc(&db, bytes), "cudaMalloc");
  check(cudaMalloc(&dq, bytes), "cudaMalloc");
  if (a) check(cudaMemcpy(da, a, bytes, cudaMemcpyHostToDevice), "cudaMemcpy");
  check(cudaMemcpy(db, b, bytes, cudaMemcpyHostToDevice), "cudaMemcpy");
  const unsigned threads = 256;
  const auto blocks = static_cast<unsigned>((n + threads - 1) / threads);
  normal_divisions<<<blocks, threads>>>(da, db, dq, n);
  check(cudaGetLastError(), "normal_divisions");
  check(cudaMemcpy(q, dq, bytes, cudaMemcpyDeviceToHost), "cudaMemcpy");
  cudaFree(da);
  cudaFree(db);
  cudaFree(dq);
}

}  // namespace

void device_normal_reciprocals(const double* x, double* r, std::size_t n, int device) {
  device_divisions(nullptr, x, r, n, device);
}

void device_normal_quotients(const double* a, const double* b, double* q, std::size_t n,
                             int device) {
  device_divisions(a, b, q, n, device);
}

MeasuredRate measure_copy_bandwidth(std::size_t bytes, int device) {
  check(cudaSetDevice(device), "cudaSetDevice");
  void *a = nullptr, *b = nullptr;
  check(cudaMalloc(&a, bytes), "cudaMalloc");
  check(cudaMalloc(&b, bytes), "cudaMalloc");
  check(cudaMemset(a, 1, bytes), "cudaMemset");
  const double s = median_seconds(
      9, [&] { check(cudaMemcpy(b, a, bytes, cudaMemcpyDeviceToDevice), "cudaMemcpy"); });
  cudaFree(a);
  cudaFree(b);
  return {2.0 * static_cast<double>(bytes) / s, s};
}

}  // namespace bubbly::gpu
