#pragma once
// The batched interface: integrate every system of a batch from t0 to t1, each with its own
// adaptive step size, on the CPU with OpenMP. Host only (the GPU backend launches the same
// single-system integrators, Dopri5::integrate / Rosenbrock::integrate / Rk4::integrate, from
// its kernels).
//
// Layout (structure of arrays, as the GPU kernels want for coalesced access): component k of
// system i is y[k * stride + i], stride >= count (0 means count). h[i] is system i's step size,
// in and out (<= 0 on input: the integrator estimates one). status[i] is set for every system.
//
//   auto system_at = [&](long i) { return IkwParticleSystem::make(params, rho[i]); };
//   BatchArrays a{y.data(), 0, h.data(), status.data()};
//   BatchResult r = integrate_batch(parse_method("dopri5"), system_at, n, t0, t1, a, tol, ctl);
//   if (!r.ok()) ... r.failures[0].index, .t, .status, status_text(.status)
//
// A failing system is left at the last state it reached and flagged; the others are untouched.
// The batch itself never throws for a failing system.
#include <omp.h>

#include <algorithm>
#include <ostream>
#include <string>
#include <type_traits>
#include <utility>
#include <vector>

#include "solvers/batch_types.hpp"
#include "solvers/cvode.hpp"
#include "solvers/dopri5.hpp"
#include "solvers/method.hpp"
#include "solvers/ode.hpp"
#include "solvers/rk4.hpp"
#include "solvers/rosenbrock.hpp"

namespace bubbly::ode {

/// SUNDIALS-style final statistics (CVodePrintAllStats' table layout).
void print_stats(std::ostream& os, const Stats& s);
/// One line per failure: index, time, reason.
void print_failures(std::ostream& os, const std::vector<Failure>& failures);

namespace detail {

/// Per-thread worker of a header-only method: the method's integrate with fixed settings.
template <class M, int N>
struct PlainWorker {
  Tolerances<N> tol;
  StepControl ctl;
  template <class S>
  Outcome integrate(const S& s, double t0, double t1, double* y, double& h, Stats& st) {
    return M::integrate(s, t0, t1, y, h, tol, ctl, st);
  }
  std::string message() const { return {}; }
};

template <class M, int N>
struct WorkerFor {
  using type = PlainWorker<M, N>;
  static type make(const Tolerances<N>& tol, const StepControl& ctl) { return {tol, ctl}; }
};

template <int N>
struct WorkerFor<Cvode, N> {
  using type = CvodeSolver<N>;
  static type make(const Tolerances<N>& tol, const StepControl& ctl) { return type(tol, ctl); }
};

}  // namespace detail

/// The batch with method M (Dopri5, Rosenbrock, Rk4 or Cvode), chosen at compile time.
/// system_at(i) returns system i (by value or reference); it is called once per system per call
/// from the worker threads, so it must be thread-safe and not throw. threads <= 0: OpenMP's
/// default.
template <class M, class SystemAt, int N>
BatchResult integrate_batch_with(SystemAt&& system_at, long count, double t0, double t1,
                                 const BatchArrays& a, const Tolerances<N>& tol,
                                 const StepControl& ctl, int threads = 1) {
  using System = std::remove_cvref_t<decltype(system_at(0L))>;
  static_assert(OdeSystem<System>, "system_at(i) must return an ODE system (solvers/ode.hpp)");
  static_assert(System::size == N, "the tolerances' size differs from the system's");
  const long stride = a.stride > 0 ? a.stride : count;
  const int nt = threads > 0 ? threads : omp_get_max_threads();

  using Factory = detail::WorkerFor<M, N>;
  std::vector<typename Factory::type> workers;
  workers.reserve(static_cast<size_t>(nt));
  for (int w = 0; w < nt; ++w) workers.push_back(Factory::make(tol, ctl));
  std::vector<Stats> stats(static_cast<size_t>(nt));
  std::vector<std::vector<Failure>> failed(static_cast<size_t>(nt));

#pragma omp parallel num_threads(nt)
  {
    const auto w = static_cast<size_t>(omp_get_thread_num());
    auto& worker = workers[w];
    Stats& st = stats[w];
#pragma omp for schedule(dynamic, 64)
    for (long i = 0; i < count; ++i) {
      decltype(auto) sys = system_at(i);
      double y[N];
      for (int k = 0; k < N; ++k) y[k] = a.y[k * stride + i];
      double h = a.h ? a.h[i] : 0.0;
      const Outcome o = worker.integrate(sys, t0, t1, y, h, st);
      for (int k = 0; k < N; ++k) a.y[k * stride + i] = y[k];
      if (a.h) a.h[i] = h;
      if (a.status) a.status[i] = o.status;
      if (o.status != Status::ok) failed[w].push_back({i, o.t, o.status, worker.message()});
    }
  }

  BatchResult r;
  for (int w = 0; w < nt; ++w) {
    r.stats += stats[static_cast<size_t>(w)];
    auto& f = failed[static_cast<size_t>(w)];
    r.failures.insert(r.failures.end(), std::make_move_iterator(f.begin()),
                      std::make_move_iterator(f.end()));
  }
  std::sort(r.failures.begin(), r.failures.end(),
            [](const Failure& x, const Failure& y) { return x.index < y.index; });
  r.stats.failures = static_cast<long>(r.failures.size());
  return r;
}

/// The batch with the method named at run time: one dispatch per call.
template <class SystemAt, int N>
BatchResult integrate_batch(Method method, SystemAt&& system_at, long count, double t0, double t1,
                            const BatchArrays& a, const Tolerances<N>& tol, const StepControl& ctl,
                            int threads = 1) {
  switch (method) {
    case Method::dopri5:
      return integrate_batch_with<Dopri5>(system_at, count, t0, t1, a, tol, ctl, threads);
    case Method::rosenbrock:
      return integrate_batch_with<Rosenbrock>(system_at, count, t0, t1, a, tol, ctl, threads);
    case Method::cvode:
      return integrate_batch_with<Cvode>(system_at, count, t0, t1, a, tol, ctl, threads);
    case Method::rk4:
      return integrate_batch_with<Rk4>(system_at, count, t0, t1, a, tol, ctl, threads);
  }
  return {};
}

}  // namespace bubbly::ode
