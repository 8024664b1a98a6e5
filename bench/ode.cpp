#include "bench/ode.hpp"

#include <benchmark/benchmark.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <map>
#include <memory>
#include <mutex>
#include <string>
#include <vector>

#include "physics/ikw_particle.hpp"
#include "solvers/batch.hpp"

namespace bubbly {

namespace {

constexpr double t_end = 10e-6;
constexpr long reference_sample = 200;

// Tolerances asked as one number: atol scaled with rtol by R0 and 1 m/s (|R'| reaches 80 m/s).
ode::Tolerances<2> tolerances(double rtol, double R0) { return {rtol, {rtol * R0, rtol}}; }

struct OdeBatch {
  IkwParams params;
  std::vector<IkwParticleSystem> systems;
  std::vector<long> sample;       // systems with a reference
  std::vector<double> reference;  // their R at t_end

  explicit OdeBatch(long n) {
    const double rho0 = ikw_initial_density(params);
    systems.reserve(static_cast<size_t>(n));
    for (long i = 0; i < n; ++i)
      systems.push_back(IkwParticleSystem::make(params, ode_bench_density(rho0, i, n)));
    const long m = std::min(n, reference_sample);
    for (long k = 0; k < m; ++k) sample.push_back(m > 1 ? k * (n - 1) / (m - 1) : 0);
  }

  /// Integrates the systems `which` (all if empty) from rest at R0 to t_end; returns R(t_end).
  ode::BatchResult run(ode::Method method, double rtol, const ode::StepControl& ctl,
                       const std::vector<long>& which, std::vector<double>& y) const {
    const long n =
        which.empty() ? static_cast<long>(systems.size()) : static_cast<long>(which.size());
    y.assign(static_cast<size_t>(2 * n), 0.0);
    std::fill(y.begin(), y.begin() + n, params.R0);
    auto at = [&](long i) -> const IkwParticleSystem& {
      return systems[static_cast<size_t>(which.empty() ? i : which[static_cast<size_t>(i)])];
    };
    return ode::integrate_batch(method, at, n, 0.0, t_end, {y.data(), n},
                                tolerances(rtol, params.R0), ctl, 1);
  }

  void compute_reference() {
    if (!reference.empty()) return;
    std::vector<double> y;
    const auto r = run(ode::Method::dopri5, 1e-12, {}, sample, y);
    if (!r.ok()) std::fprintf(stderr, "bench ode: the reference run failed\n");
    reference.assign(y.begin(), y.begin() + static_cast<long>(sample.size()));
  }

  double max_relative_error(const std::vector<double>& y) const {
    double e = 0.0;
    for (size_t k = 0; k < sample.size(); ++k)
      e = std::max(e, std::fabs(y[static_cast<size_t>(sample[k])] / reference[k] - 1.0));
    return e;
  }
};

OdeBatch& batch_for(long n) {
  static std::mutex mutex;
  static std::map<long, std::unique_ptr<OdeBatch>> cache;
  std::lock_guard<std::mutex> lock(mutex);
  auto& b = cache[n];
  if (!b) b = std::make_unique<OdeBatch>(n);
  b->compute_reference();
  return *b;
}

void ode_batch(benchmark::State& state, ode::Method method, double rtol, long n, long steps) {
  const OdeBatch& b = batch_for(n);
  ode::StepControl ctl;
  if (steps > 0) ctl.fixed_step = t_end / static_cast<double>(steps);
  std::vector<double> y;
  ode::BatchResult r;
  for (auto _ : state) {
    r = b.run(method, rtol, ctl, {}, y);
    benchmark::DoNotOptimize(y.data());
  }
  const double dn = static_cast<double>(n);
  state.counters["systems"] = dn;
  state.counters["steps"] = static_cast<double>(r.stats.steps) / dn;
  state.counters["rejected"] = static_cast<double>(r.stats.rejected) / dn;
  state.counters["rhs_evals"] = static_cast<double>(r.stats.rhs_evals) / dn;
  state.counters["jac_evals"] = static_cast<double>(r.stats.jac_evals) / dn;
  state.counters["failures"] = static_cast<double>(r.stats.failures);
  state.counters["max_rel_err_R"] = b.max_relative_error(y);
  state.counters["s_per_system"] =
      benchmark::Counter(static_cast<double>(state.iterations()) * dn,
                         benchmark::Counter::kIsRate | benchmark::Counter::kInvert);
}

}  // namespace

void register_ode_benchmarks(long n_systems) {
  const long n = std::max(1L, n_systems);
  const double rtols[] = {1e-3, 1e-4, 1e-5, 1e-6, 1e-7, 1e-8, 1e-9, 1e-10, 1e-11, 1e-12};
  for (const auto& entry : ode::method_table) {
    if (!entry.adaptive) continue;
    for (double rtol : rtols) {
      if (rtol < 1e-10 && entry.method != ode::Method::cvode) continue;
      char name[96];
      std::snprintf(name, sizeof name, "ode/%s/rtol:%.0e/n:%ld", std::string(entry.name).c_str(),
                    rtol, n);
      benchmark::RegisterBenchmark(name, ode_batch, entry.method, rtol, n, 0L)
          ->Unit(benchmark::kMillisecond)
          ->UseRealTime();
    }
  }
  for (long steps : {1000L, 3000L, 10000L, 30000L}) {
    char name[96];
    std::snprintf(name, sizeof name, "ode/rk4/steps:%ld/n:%ld", steps, n);
    benchmark::RegisterBenchmark(name, ode_batch, ode::Method::rk4, 0.0, n, steps)
        ->Unit(benchmark::kMillisecond)
        ->UseRealTime();
  }
}

}  // namespace bubbly
