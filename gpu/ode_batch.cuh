#pragma once
// The kernel of the batched bubble ODE: one thread per system, each running a single-system
// integrator of solvers/ (Dopri5, Rosenbrock, Rk4: M) on the system medium.at_density(rho[i])
// held in its registers and local memory. Device code, for .cu files only; host code uses
// gpu/ode_batch.hpp.
//
// Layout as in solvers/batch.hpp, with the device arrays packed: component k of system i is
// y[k * n + i], so that consecutive threads touch consecutive addresses. The counters of
// ode::Stats are summed per warp by shuffles and then by one atomic add per warp and counter:
// integer sums, so the totals do not depend on the order the warps finish in.
#include "solvers/ode.hpp"

namespace bubbly::gpu::detail {

/// The order of ode::Stats' counters in the device array of totals.
enum StatSlot : int {
  stat_steps,
  stat_rejected,
  stat_rhs,
  stat_jac,
  stat_lu,
  stat_newton,
  stat_failures,
  stat_count
};

/// Adds v over the warp into *total. Every lane of the warp must call it (the kernel keeps
/// the threads past the end of the batch alive for this).
__device__ inline void warp_add(unsigned long long* total, long long v) {
  for (int offset = 16; offset > 0; offset /= 2) v += __shfl_down_sync(0xffffffffu, v, offset);
  if ((threadIdx.x & 31u) == 0 && v != 0) atomicAdd(total, static_cast<unsigned long long>(v));
}

/// Integrates system i = medium.at_density(rho[i]) for i < n from t0 to t1. h may be null
/// (every system estimates its first step). status and t_reached are written for every
/// system; stats[stat_count] is added to. The block size must be a multiple of 32.
template <class M, class Medium>
__global__ void integrate_at_densities(Medium medium, const double* __restrict__ rho, long n,
                                       double t0, double t1, double* __restrict__ y,
                                       double* __restrict__ h, ode::Status* __restrict__ status,
                                       double* __restrict__ t_reached,
                                       ode::Tolerances<Medium::size> tol, ode::StepControl ctl,
                                       unsigned long long* __restrict__ stats) {
  constexpr int N = Medium::size;
  const long i = blockIdx.x * static_cast<long>(blockDim.x) + threadIdx.x;
  ode::Stats st;
  if (i < n) {
    const auto sys = medium.at_density(rho[i]);
    double yi[N];
    for (int k = 0; k < N; ++k) yi[k] = y[k * n + i];
    double hi = h ? h[i] : 0.0;
    const ode::Outcome o = M::integrate(sys, t0, t1, yi, hi, tol, ctl, st);
    for (int k = 0; k < N; ++k) y[k * n + i] = yi[k];
    if (h) h[i] = hi;
    status[i] = o.status;
    t_reached[i] = o.t;
    st.failures = o.status == ode::Status::ok ? 0 : 1;
  }
  warp_add(stats + stat_steps, st.steps);
  warp_add(stats + stat_rejected, st.rejected);
  warp_add(stats + stat_rhs, st.rhs_evals);
  warp_add(stats + stat_jac, st.jac_evals);
  warp_add(stats + stat_lu, st.lu_decompositions);
  warp_add(stats + stat_newton, st.newton_iterations);
  warp_add(stats + stat_failures, st.failures);
}

}  // namespace bubbly::gpu::detail
