#pragma once
// The launches of the layer kernels for one build variant (fused multiply-adds on or off):
// included by gpu/layer_kernels.cu and gpu/layer_kernels_nofma.cu, which differ only in
// -fmad and in the Variant tag that keeps their kernels apart.
#include <cuda_runtime.h>

#include <type_traits>

#include "gpu/cluster_launch.cuh"
#include "gpu/layer_exec.cuh"
#include "gpu/layer_resident.hpp"
#include "solvers/dopri5.hpp"
#include "solvers/rk4.hpp"
#include "solvers/rosenbrock.hpp"

namespace bubbly::gpu::detail {

template <class Variant, class Method, class Kernel, class Medium>
__global__ void __launch_bounds__(layer_block_size)
    run_layers_kernel(const LayerModel<Kernel, Medium>* __restrict__ models,
                      const LayerArrays* __restrict__ arrays, double target, double t_stop,
                      long max_steps, StepRule rule) {
  __shared__ double shared[block_reduction_doubles];
  BlockExec ex{shared};
  ex.time_phases(arrays[blockIdx.x].s, threadIdx.x == 0);
  layer_run_to<Method>(ex, models[blockIdx.x], arrays[blockIdx.x], target, t_stop, max_steps, rule);
}

template <class Variant, class Kernel, class Medium>
__global__ void __launch_bounds__(layer_block_size)
    synchronise_layers_kernel(const LayerModel<Kernel, Medium>* __restrict__ models,
                              const LayerArrays* __restrict__ arrays, bool stale) {
  __shared__ double shared[block_reduction_doubles];
  BlockExec ex{shared};
  layer_synchronise(ex, models[blockIdx.x], arrays[blockIdx.x], stale);
}

// The single layer's kernels take its model and array table by value (__grid_constant__): the
// parameters sit in the constant bank, which the instructions read as operands, so that the
// constants and the arrays' addresses are not loads through the L1 cache, which a phase's
// barrier (acquire at grid or cluster scope) leaves to be refilled from L2 at every phase's
// start. An ensemble's blocks each index their own (models[blockIdx.x]).
template <class Variant, class Method, class Kernel, class Medium>
__global__ void __launch_bounds__(layer_block_size)
    run_layer_grid_kernel(const __grid_constant__ LayerModel<Kernel, Medium> model,
                          const __grid_constant__ LayerArrays arrays, unsigned long long* slots,
                          double target, double t_stop, long max_steps, StepRule rule) {
  __shared__ double shared[block_reduction_doubles];
  GridExec ex{shared, slots};
  ex.time_phases(arrays.s, GridExec::is_lead());
  layer_run_to<Method>(ex, model, arrays, target, t_stop, max_steps, rule);
}

template <class Variant, class Kernel, class Medium>
__global__ void __launch_bounds__(layer_block_size)
    synchronise_layer_grid_kernel(const __grid_constant__ LayerModel<Kernel, Medium> model,
                                  const __grid_constant__ LayerArrays arrays,
                                  unsigned long long* slots, bool stale) {
  __shared__ double shared[block_reduction_doubles];
  GridExec ex{shared, slots};
  layer_synchronise(ex, model, arrays, stale);
}

static_assert(cluster_max_blocks * cluster_block_size / 32 <= cluster_max_warps,
              "a cluster's warps must fit ClusterExec's reduction");

// The blocks an SM the cluster's run kernel is compiled for. A cluster puts one block on an
// SM, so this bounds registers, not occupancy: 3 holds ptxas to 168 registers a thread
// (65536 / (3 x 128), rounded down to 8). For dopri5 that is the count it takes unbound too,
// but allocated with fewer spills (at 1208202, 28/76 B of spill stores/loads against 80/216 B),
// and 0.5% (H100) to 0.8% (H200) fewer cycles a step of the seed (docs/gpu-tuning-log.md, "The
// launch bound, timed"); rk4's allocation is the same either way (168 registers, no spills).
// Rosenbrock's kernel takes 255 registers unbound and spills 608 B bound: it gets 1, which
// ptxas treats as no bound (the same 255 registers).
template <class Method>
inline constexpr int cluster_min_blocks_per_sm = std::is_same_v<Method, ode::Rosenbrock> ? 1 : 3;

template <class Variant, class Method, class Kernel, class Medium>
__global__ void __launch_bounds__(cluster_block_size, cluster_min_blocks_per_sm<Method>)
    run_layer_cluster_kernel(const __grid_constant__ LayerModel<Kernel, Medium> model,
                             const __grid_constant__ LayerArrays arrays, double target,
                             double t_stop, long max_steps, StepRule rule) {
  __shared__ double shared[cluster_reduction_doubles];
  ClusterExec ex{shared};
  ClusterExec::barrier();  // every block running before any writes into its shared memory
  ex.time_phases(arrays.s, ClusterExec::is_lead());
  layer_run_to<Method>(ex, model, arrays, target, t_stop, max_steps, rule);
  ClusterExec::barrier();  // none leaves while another may still write into its shared memory
}

template <class Variant, class Kernel, class Medium>
__global__ void __launch_bounds__(cluster_block_size)
    synchronise_layer_cluster_kernel(const __grid_constant__ LayerModel<Kernel, Medium> model,
                                     const __grid_constant__ LayerArrays arrays, bool stale) {
  __shared__ double shared[cluster_reduction_doubles];
  ClusterExec ex{shared};
  ClusterExec::barrier();
  layer_synchronise(ex, model, arrays, stale);
  ClusterExec::barrier();
}

/// A cooperative launch of `kernel` over as many blocks as can be resident at once (a grid
/// sync needs them all resident), at most one per layer_block_size particles; their number
/// into *blocks_out where given.
template <class KernelFn>
cudaError_t launch_cooperative(KernelFn kernel, long n, void** args,
                               unsigned* blocks_out = nullptr) {
  int device = 0, per_sm = 0, sms = 0;
  cudaError_t e = cudaGetDevice(&device);
  if (e == cudaSuccess)
    e = cudaOccupancyMaxActiveBlocksPerMultiprocessor(&per_sm, kernel, layer_block_size, 0);
  if (e == cudaSuccess) e = cudaDeviceGetAttribute(&sms, cudaDevAttrMultiProcessorCount, device);
  if (e != cudaSuccess) return e;
  const long wanted = (n + layer_block_size - 1) / layer_block_size;
  const long resident = static_cast<long>(per_sm) * sms;
  const auto blocks = static_cast<unsigned>(wanted < resident ? wanted : resident);
  if (blocks_out) *blocks_out = blocks;
  return cudaLaunchCooperativeKernel(reinterpret_cast<void*>(kernel), blocks, layer_block_size,
                                     args, 0, nullptr);
}

template <class Variant, class Kernel>
cudaError_t launch_run_grid(ode::Method method, const LayerModel<Kernel, IkwParticleSystem>& model,
                            const LayerArrays& arrays, long n, unsigned long long* slots,
                            double target, double t_stop, long max_steps, StepRule rule,
                            unsigned& blocks) {
  LayerModel<Kernel, IkwParticleSystem> model_value = model;  // for the arguments' addresses
  LayerArrays arrays_value = arrays;
  void* args[] = {&model_value, &arrays_value, &slots, &target, &t_stop, &max_steps, &rule};
  switch (method) {
    case ode::Method::dopri5:
      return launch_cooperative(
          run_layer_grid_kernel<Variant, ode::Dopri5, Kernel, IkwParticleSystem>, n, args, &blocks);
    case ode::Method::rosenbrock:
      return launch_cooperative(
          run_layer_grid_kernel<Variant, ode::Rosenbrock, Kernel, IkwParticleSystem>, n, args,
          &blocks);
    case ode::Method::rk4:
      return launch_cooperative(run_layer_grid_kernel<Variant, ode::Rk4, Kernel, IkwParticleSystem>,
                                n, args, &blocks);
    case ode::Method::cvode:
      break;  // refused by the caller
  }
  return cudaSuccess;
}

template <class Variant, class Kernel>
cudaError_t launch_synchronise_grid(const LayerModel<Kernel, IkwParticleSystem>& model,
                                    const LayerArrays& arrays, long n, unsigned long long* slots,
                                    bool stale) {
  LayerModel<Kernel, IkwParticleSystem> model_value = model;
  LayerArrays arrays_value = arrays;
  void* args[] = {&model_value, &arrays_value, &slots, &stale};
  return launch_cooperative(synchronise_layer_grid_kernel<Variant, Kernel, IkwParticleSystem>, n,
                            args);
}

/// Whether one cluster of `shape` can be resident on the device for `kernel` (its blocks on
/// SMs of one GPC, with their registers and shared memory).
template <class... Params>
cudaError_t cluster_fits(void (*kernel)(Params...), ClusterShape shape, bool& fits) {
  fits = false;
  cudaError_t e = cudaFuncSetAttribute(kernel, cudaFuncAttributeNonPortableClusterSizeAllowed, 1);
  if (e != cudaSuccess) return e;
  cudaLaunchAttribute attribute;
  const cudaLaunchConfig_t config = cluster_config(shape, attribute);
  int clusters = 0;
  e = cudaOccupancyMaxActiveClusters(&clusters, reinterpret_cast<const void*>(kernel), &config);
  if (e == cudaErrorInvalidClusterSize || e == cudaErrorInvalidValue) {
    (void)cudaGetLastError();  // a shape the device cannot take is an answer here, no error
    return cudaSuccess;
  }
  fits = e == cudaSuccess && clusters > 0;
  return e;
}

template <class Variant, class Kernel>
cudaError_t launch_run_cluster(ode::Method method,
                               const LayerModel<Kernel, IkwParticleSystem>& model,
                               const LayerArrays& arrays, ClusterShape shape, double target,
                               double t_stop, long max_steps, StepRule rule) {
  switch (method) {
    case ode::Method::dopri5:
      return launch_as_cluster(
          run_layer_cluster_kernel<Variant, ode::Dopri5, Kernel, IkwParticleSystem>, shape, model,
          arrays, target, t_stop, max_steps, rule);
    case ode::Method::rosenbrock:
      return launch_as_cluster(
          run_layer_cluster_kernel<Variant, ode::Rosenbrock, Kernel, IkwParticleSystem>, shape,
          model, arrays, target, t_stop, max_steps, rule);
    case ode::Method::rk4:
      return launch_as_cluster(
          run_layer_cluster_kernel<Variant, ode::Rk4, Kernel, IkwParticleSystem>, shape, model,
          arrays, target, t_stop, max_steps, rule);
    case ode::Method::cvode:
      break;  // refused by the caller
  }
  return cudaSuccess;
}

template <class Variant, class Kernel>
cudaError_t launch_synchronise_cluster(const LayerModel<Kernel, IkwParticleSystem>& model,
                                       const LayerArrays& arrays, ClusterShape shape, bool stale) {
  return launch_as_cluster(synchronise_layer_cluster_kernel<Variant, Kernel, IkwParticleSystem>,
                           shape, model, arrays, stale);
}

template <class Variant, class Kernel>
cudaError_t cluster_shape_fits(ode::Method method, ClusterShape shape, bool& fits) {
  // The kernels of the three methods differ in registers; the synchronise kernel needs fewer.
  switch (method) {
    case ode::Method::rosenbrock:
      return cluster_fits(
          run_layer_cluster_kernel<Variant, ode::Rosenbrock, Kernel, IkwParticleSystem>, shape,
          fits);
    case ode::Method::rk4:
      return cluster_fits(run_layer_cluster_kernel<Variant, ode::Rk4, Kernel, IkwParticleSystem>,
                          shape, fits);
    default:
      return cluster_fits(run_layer_cluster_kernel<Variant, ode::Dopri5, Kernel, IkwParticleSystem>,
                          shape, fits);
  }
}

/// Launches on the default stream; errors are the caller's to check.
template <class Variant, class Kernel>
void launch_run(ode::Method method, const LayerModel<Kernel, IkwParticleSystem>* models,
                const LayerArrays* arrays, int layers, double target, double t_stop, long max_steps,
                StepRule rule) {
  switch (method) {
    case ode::Method::dopri5:
      run_layers_kernel<Variant, ode::Dopri5>
          <<<layers, layer_block_size>>>(models, arrays, target, t_stop, max_steps, rule);
      break;
    case ode::Method::rosenbrock:
      run_layers_kernel<Variant, ode::Rosenbrock>
          <<<layers, layer_block_size>>>(models, arrays, target, t_stop, max_steps, rule);
      break;
    case ode::Method::rk4:
      run_layers_kernel<Variant, ode::Rk4>
          <<<layers, layer_block_size>>>(models, arrays, target, t_stop, max_steps, rule);
      break;
    case ode::Method::cvode:
      break;  // refused by the caller
  }
}

template <class Variant, class Kernel>
void launch_synchronise(const LayerModel<Kernel, IkwParticleSystem>* models,
                        const LayerArrays* arrays, int layers, bool stale) {
  synchronise_layers_kernel<Variant><<<layers, layer_block_size>>>(models, arrays, stale);
}

}  // namespace bubbly::gpu::detail
