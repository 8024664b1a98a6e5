#pragma once
// `bubbly bench ode`: speed against accuracy of the per-particle bubble integrators.

namespace bubbly {

/// Registers with Google Benchmark, for each integrator and rtol (1e-3 ... 1e-10; cvode also
/// 1e-11 and 1e-12, where it first reaches 1e-6 in R), a benchmark that integrates a batch of
/// n_systems rho-frozen IKW particles (seed defaults, mixture density frozen 0.5% ... 1.5%
/// below its initial value) from rest at R0 over 10 us on one thread; rk4 runs at fixed step
/// counts instead of tolerances. Counters per system: steps, rejected steps, RHS and Jacobian
/// evaluations; and the largest relative error in R at 10 us against dopri5 at rtol 1e-12 on a
/// sample of up to 200 systems (computed once per batch size, before the first timing).
void register_ode_benchmarks(long n_systems = 100000);

/// The frozen mixture density of system i of n in these batches: 0.5% ... 1.5% below rho0.
inline double ode_bench_density(double rho0, long i, long n) {
  const double f = n > 1 ? static_cast<double>(i) / static_cast<double>(n - 1) : 0.5;
  return rho0 * (1.0 - 0.005 - 0.01 * f);
}

/// The same batches on the GPU (builds with CUDA, and only when a device is found), for
/// n = 1e3 ... 1e7 systems whatever n_systems: `ode_batch_gpu/METHOD/...`, timed over a whole
/// call (densities and states in, states out), with counters of system-steps and RHS
/// evaluations per second, the kernel's share of the time, and the error as above. Returns
/// how many it registered.
int register_gpu_ode_benchmarks();

}  // namespace bubbly
