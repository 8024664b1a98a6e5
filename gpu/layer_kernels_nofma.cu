// The layer kernels, built with -fmad=false (gpu/CMakeLists.txt): the roundings of the host code.
#include "gpu/layer_kernels.hpp"
#include "gpu/layer_launch.cuh"

namespace bubbly::gpu::detail {

template void launch_run<NoFusedMultiplyAdd, CubicSpline<1>>(
    ode::Method, const LayerModel<CubicSpline<1>, IkwParticleSystem>*, const LayerArrays*, int,
    double, double, long, StepRule);
template void launch_synchronise<NoFusedMultiplyAdd, CubicSpline<1>>(
    const LayerModel<CubicSpline<1>, IkwParticleSystem>*, const LayerArrays*, int, bool);

template cudaError_t launch_run_grid<NoFusedMultiplyAdd, CubicSpline<1>>(
    ode::Method, const LayerModel<CubicSpline<1>, IkwParticleSystem>&, const LayerArrays&, long,
    unsigned long long*, double, double, long, StepRule, unsigned&);
template cudaError_t launch_synchronise_grid<NoFusedMultiplyAdd, CubicSpline<1>>(
    const LayerModel<CubicSpline<1>, IkwParticleSystem>&, const LayerArrays&, long,
    unsigned long long*, bool);

template cudaError_t launch_run_cluster<NoFusedMultiplyAdd, CubicSpline<1>>(
    ode::Method, const LayerModel<CubicSpline<1>, IkwParticleSystem>&, const LayerArrays&,
    ClusterShape, double, double, long, StepRule);
template cudaError_t launch_synchronise_cluster<NoFusedMultiplyAdd, CubicSpline<1>>(
    const LayerModel<CubicSpline<1>, IkwParticleSystem>&, const LayerArrays&, ClusterShape, bool);
template cudaError_t cluster_shape_fits<NoFusedMultiplyAdd, CubicSpline<1>>(ode::Method,
                                                                            ClusterShape, bool&);

}  // namespace bubbly::gpu::detail
