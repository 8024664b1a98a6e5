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

}  // namespace bubbly
