#pragma once
// The launches of the layer kernels for one build variant (fused multiply-adds on or off):
// included by gpu/layer_kernels.cu and gpu/layer_kernels_nofma.cu, which differ only in
// -fmad and in the Variant tag that keeps their kernels apart.
#include <cuda_runtime.h>

#include "gpu/layer_exec.cuh"
#include "gpu/layer_resident.hpp"
#include "solvers/dopri5.hpp"
#include "solvers/rk4.hpp"
#include "solvers/rosenbrock.hpp"

namespace bubbly::gpu::detail {

/// One block per layer, the layer staged in `pool_bytes` of dynamic shared memory for the
/// call (stage_layer) and copied back at its end.
template <class Variant, class Method, class Kernel, class Medium>
__global__ void __launch_bounds__(layer_block_size)
    run_layers_kernel(const LayerModel<Kernel, Medium>* __restrict__ models,
                      const LayerArrays* __restrict__ arrays, double target, double t_stop,
                      long max_steps, StepRule rule, std::size_t pool_bytes) {
  __shared__ double shared[block_reduction_doubles];
  extern __shared__ __align__(8) unsigned char pool[];
  BlockExec ex{shared};
  const LayerModel<Kernel, Medium>& M = models[blockIdx.x];
  const LayerArrays global = arrays[blockIdx.x];
  LayerArrays A = global;
  stage_layer(A, M.n, pool, pool_bytes);
  copy_staged(global, A, M.n);
  layer_run_to<Method>(ex, M, A, target, t_stop, max_steps, rule);  // ends in a barrier
  copy_staged(A, global, M.n);
}

/// Dynamic shared memory for a launch of `kernel` whose largest layer has `n_max` particles:
/// the whole layer if it fits in what the device lets a block opt in to, else that much (the
/// arrays that do not fit stay in global memory).
template <class KernelFn>
cudaError_t staging_bytes(KernelFn kernel, long n_max, std::size_t& bytes) {
  int device = 0, optin = 0;
  cudaError_t e = cudaGetDevice(&device);
  if (e == cudaSuccess)
    e = cudaDeviceGetAttribute(&optin, cudaDevAttrMaxSharedMemoryPerBlockOptin, device);
  if (e != cudaSuccess) return e;
  const std::size_t available =
      static_cast<std::size_t>(optin) - block_reduction_doubles * sizeof(double);
  const std::size_t wanted = staged_layer_bytes(n_max);
  bytes = wanted < available ? wanted : available;
  return cudaFuncSetAttribute(kernel, cudaFuncAttributeMaxDynamicSharedMemorySize,
                              static_cast<int>(bytes));
}

template <class Variant, class Kernel, class Medium>
__global__ void __launch_bounds__(layer_block_size)
    synchronise_layers_kernel(const LayerModel<Kernel, Medium>* __restrict__ models,
                              const LayerArrays* __restrict__ arrays, bool stale) {
  __shared__ double shared[block_reduction_doubles];
  BlockExec ex{shared};
  layer_synchronise(ex, models[blockIdx.x], arrays[blockIdx.x], stale);
}

template <class Variant, class Method, class Kernel, class Medium>
__global__ void __launch_bounds__(layer_block_size)
    run_layer_grid_kernel(const LayerModel<Kernel, Medium>* __restrict__ models,
                          const LayerArrays* __restrict__ arrays, unsigned long long* slots,
                          double target, double t_stop, long max_steps, StepRule rule) {
  __shared__ double shared[block_reduction_doubles];
  GridExec ex{shared, slots};
  layer_run_to<Method>(ex, models[0], arrays[0], target, t_stop, max_steps, rule);
}

template <class Variant, class Kernel, class Medium>
__global__ void __launch_bounds__(layer_block_size)
    synchronise_layer_grid_kernel(const LayerModel<Kernel, Medium>* __restrict__ models,
                                  const LayerArrays* __restrict__ arrays, unsigned long long* slots,
                                  bool stale) {
  __shared__ double shared[block_reduction_doubles];
  GridExec ex{shared, slots};
  layer_synchronise(ex, models[0], arrays[0], stale);
}

/// A cooperative launch of `kernel` over as many blocks as can be resident at once (a grid
/// sync needs them all resident), at most one per layer_block_size particles.
template <class KernelFn>
cudaError_t launch_cooperative(KernelFn kernel, long n, void** args) {
  int device = 0, per_sm = 0, sms = 0;
  cudaError_t e = cudaGetDevice(&device);
  if (e == cudaSuccess)
    e = cudaOccupancyMaxActiveBlocksPerMultiprocessor(&per_sm, kernel, layer_block_size, 0);
  if (e == cudaSuccess) e = cudaDeviceGetAttribute(&sms, cudaDevAttrMultiProcessorCount, device);
  if (e != cudaSuccess) return e;
  const long wanted = (n + layer_block_size - 1) / layer_block_size;
  const long resident = static_cast<long>(per_sm) * sms;
  const auto blocks = static_cast<unsigned>(wanted < resident ? wanted : resident);
  return cudaLaunchCooperativeKernel(reinterpret_cast<void*>(kernel), blocks, layer_block_size,
                                     args, 0, nullptr);
}

template <class Variant, class Kernel>
cudaError_t launch_run_grid(ode::Method method, const LayerModel<Kernel, IkwParticleSystem>* models,
                            const LayerArrays* arrays, long n, unsigned long long* slots,
                            double target, double t_stop, long max_steps, StepRule rule) {
  void* args[] = {&models, &arrays, &slots, &target, &t_stop, &max_steps, &rule};
  switch (method) {
    case ode::Method::dopri5:
      return launch_cooperative(
          run_layer_grid_kernel<Variant, ode::Dopri5, Kernel, IkwParticleSystem>, n, args);
    case ode::Method::rosenbrock:
      return launch_cooperative(
          run_layer_grid_kernel<Variant, ode::Rosenbrock, Kernel, IkwParticleSystem>, n, args);
    case ode::Method::rk4:
      return launch_cooperative(run_layer_grid_kernel<Variant, ode::Rk4, Kernel, IkwParticleSystem>,
                                n, args);
    case ode::Method::cvode:
      break;  // refused by the caller
  }
  return cudaSuccess;
}

template <class Variant, class Kernel>
cudaError_t launch_synchronise_grid(const LayerModel<Kernel, IkwParticleSystem>* models,
                                    const LayerArrays* arrays, long n, unsigned long long* slots,
                                    bool stale) {
  void* args[] = {&models, &arrays, &slots, &stale};
  return launch_cooperative(synchronise_layer_grid_kernel<Variant, Kernel, IkwParticleSystem>, n,
                            args);
}

template <class Variant, class Method, class Kernel>
cudaError_t launch_run_with(const LayerModel<Kernel, IkwParticleSystem>* models,
                            const LayerArrays* arrays, int layers, long n_max, double target,
                            double t_stop, long max_steps, StepRule rule) {
  const auto kernel = run_layers_kernel<Variant, Method, Kernel, IkwParticleSystem>;
  std::size_t bytes = 0;
  const cudaError_t e = staging_bytes(kernel, n_max, bytes);
  if (e != cudaSuccess) return e;
  kernel<<<layers, layer_block_size, bytes>>>(models, arrays, target, t_stop, max_steps, rule,
                                              bytes);
  return cudaGetLastError();
}

/// Launches on the default stream, `n_max` the largest layer's particles.
template <class Variant, class Kernel>
cudaError_t launch_run(ode::Method method, const LayerModel<Kernel, IkwParticleSystem>* models,
                       const LayerArrays* arrays, int layers, long n_max, double target,
                       double t_stop, long max_steps, StepRule rule) {
  switch (method) {
    case ode::Method::dopri5:
      return launch_run_with<Variant, ode::Dopri5>(models, arrays, layers, n_max, target, t_stop,
                                                   max_steps, rule);
    case ode::Method::rosenbrock:
      return launch_run_with<Variant, ode::Rosenbrock>(models, arrays, layers, n_max, target,
                                                       t_stop, max_steps, rule);
    case ode::Method::rk4:
      return launch_run_with<Variant, ode::Rk4>(models, arrays, layers, n_max, target, t_stop,
                                                max_steps, rule);
    case ode::Method::cvode:
      break;  // refused by the caller
  }
  return cudaSuccess;
}

template <class Variant, class Kernel>
void launch_synchronise(const LayerModel<Kernel, IkwParticleSystem>* models,
                        const LayerArrays* arrays, int layers, bool stale) {
  synchronise_layers_kernel<Variant><<<layers, layer_block_size>>>(models, arrays, stale);
}

}  // namespace bubbly::gpu::detail
