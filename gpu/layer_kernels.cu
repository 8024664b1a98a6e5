// The layer kernels, built with nvcc's default (fused multiply-adds on).
#include "gpu/layer_kernels.hpp"
#include "gpu/layer_launch.cuh"

namespace bubbly::gpu::detail {

template void launch_run<FusedMultiplyAdd, CubicSpline<1>>(
    ode::Method, const LayerModel<CubicSpline<1>, IkwParticleSystem>*, const LayerArrays*, int,
    double, double, long, StepRule);
template void launch_synchronise<FusedMultiplyAdd, CubicSpline<1>>(
    const LayerModel<CubicSpline<1>, IkwParticleSystem>*, const LayerArrays*, int, bool);

template cudaError_t launch_run_grid<FusedMultiplyAdd, CubicSpline<1>>(
    ode::Method, const LayerModel<CubicSpline<1>, IkwParticleSystem>&, const LayerArrays&, long,
    unsigned long long*, double, double, long, StepRule, unsigned&);
template cudaError_t launch_synchronise_grid<FusedMultiplyAdd, CubicSpline<1>>(
    const LayerModel<CubicSpline<1>, IkwParticleSystem>&, const LayerArrays&, long,
    unsigned long long*, bool);

template cudaError_t launch_run_cluster<FusedMultiplyAdd, CubicSpline<1>>(
    ode::Method, const LayerModel<CubicSpline<1>, IkwParticleSystem>&, const LayerArrays&,
    ClusterShape, double, double, long, StepRule);
template cudaError_t launch_synchronise_cluster<FusedMultiplyAdd, CubicSpline<1>>(
    const LayerModel<CubicSpline<1>, IkwParticleSystem>&, const LayerArrays&, ClusterShape, bool);
template cudaError_t cluster_shape_fits<FusedMultiplyAdd, CubicSpline<1>>(ode::Method, ClusterShape,
                                                                          bool&);

}  // namespace bubbly::gpu::detail
