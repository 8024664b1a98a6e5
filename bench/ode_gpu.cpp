// `bubbly bench ode`, the GPU part: the batches of bench/ode.cpp (seed medium, mixture density
// frozen 0.5% ... 1.5% below its initial value, from rest at R0 over 10 us, atol = rtol (R0,
// 1 m/s), a first step estimated by every system) integrated by GpuBubbleBatch, so that the
// time per system compares with the CPU table of docs/performance.md. At n = 1 the batch is one
// thread alone on the card: `kernel_s_per_step` is then the latency of one step. Beside them the
// card's limits (gpu/hardware.hpp): the FP64 FMA rate, the copy bandwidth, the cluster's barrier
// and a load that misses L1.
#include <benchmark/benchmark.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <exception>
#include <map>
#include <memory>
#include <string>
#include <vector>

#include "bench/ode.hpp"
#include "gpu/device.hpp"
#include "gpu/hardware.hpp"
#include "gpu/ode_batch.hpp"
#include "physics/ikw_particle.hpp"
#include "solvers/batch.hpp"

namespace bubbly {

namespace {

constexpr double t_end = 10e-6;
constexpr long reference_sample = 200;

ode::Tolerances<2> tolerances(double rtol, double R0) { return {rtol, {rtol * R0, rtol}}; }

struct GpuOdeBatch {
  IkwParams params;
  IkwParticleSystem medium;
  std::vector<double> rho;
  std::vector<long> sample;       // systems with a reference
  std::vector<double> reference;  // their R at t_end: dopri5 at rtol 1e-12 on the CPU

  explicit GpuOdeBatch(long n)
      : medium(IkwParticleSystem::make(params, ikw_initial_density(params))) {
    const double rho0 = ikw_initial_density(params);
    rho.resize(static_cast<size_t>(n));
    for (long i = 0; i < n; ++i) rho[static_cast<size_t>(i)] = ode_bench_density(rho0, i, n);
    const long m = std::min(n, reference_sample);
    for (long k = 0; k < m; ++k) sample.push_back(m > 1 ? k * (n - 1) / (m - 1) : 0);
    std::vector<double> y(static_cast<size_t>(2 * m), 0.0);
    std::fill(y.begin(), y.begin() + m, params.R0);
    const auto r = ode::integrate_batch(
        ode::Method::dopri5,
        [&](long k) { return medium.at_density(rho[static_cast<size_t>(sample[k])]); }, m, 0.0,
        t_end, {y.data(), m}, tolerances(1e-12, params.R0), {}, 1);
    if (!r.ok()) std::fprintf(stderr, "bench ode: the reference run failed\n");
    reference.assign(y.begin(), y.begin() + m);
  }

  double max_relative_error(const std::vector<double>& y) const {
    double e = 0.0;
    for (size_t k = 0; k < sample.size(); ++k)
      e = std::max(e, std::fabs(y[static_cast<size_t>(sample[k])] / reference[k] - 1.0));
    return e;
  }
};

// One device batch for every benchmark: its buffers grow to the largest N once.
gpu::GpuBubbleBatch& device_batch() {
  static gpu::GpuBubbleBatch batch;
  return batch;
}

const GpuOdeBatch& batch_for(long n) {
  static std::map<long, std::unique_ptr<GpuOdeBatch>> cache;
  auto& b = cache[n];
  if (!b) b = std::make_unique<GpuOdeBatch>(n);
  return *b;
}

void ode_batch_gpu(benchmark::State& state, ode::Method method, double rtol, long n, long steps) {
  const GpuOdeBatch& b = batch_for(n);
  gpu::GpuBubbleBatch& device = device_batch();
  ode::StepControl ctl;
  if (steps > 0) ctl.fixed_step = t_end / static_cast<double>(steps);
  const auto tol = tolerances(rtol, b.params.R0);
  std::vector<double> y(static_cast<size_t>(2 * n));
  auto run = [&] {
    std::fill(y.begin(), y.begin() + n, b.params.R0);
    std::fill(y.begin() + n, y.end(), 0.0);
    return device.integrate(method, b.medium, b.rho.data(), n, 0.0, t_end, {y.data(), n}, tol, ctl);
  };
  try {
    run();  // the context, the module load and the buffers of this size: not timed
  } catch (const std::exception& e) {
    state.SkipWithError(e.what());
    return;
  }
  ode::BatchResult r;
  double kernel = 0.0, wall = 0.0;
  for (auto _ : state) {
    // integrate() returns once the states are back on the host: the wall time is the call's.
    const auto start = std::chrono::steady_clock::now();
    r = run();
    const double s =
        std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    state.SetIterationTime(s);
    wall += s;
    kernel += device.last_timing().kernel;
  }
  const double dn = static_cast<double>(n), it = static_cast<double>(state.iterations());
  const double steps_done = static_cast<double>(r.stats.steps);
  const double rhs = static_cast<double>(r.stats.rhs_evals);
  state.counters["systems"] = dn;
  state.counters["steps"] = steps_done / dn;
  state.counters["rejected"] = static_cast<double>(r.stats.rejected) / dn;
  state.counters["rhs_evals"] = rhs / dn;
  state.counters["jac_evals"] = static_cast<double>(r.stats.jac_evals) / dn;
  state.counters["failures"] = static_cast<double>(r.stats.failures);
  state.counters["max_rel_err_R"] = b.max_relative_error(y);
  state.counters["system_steps_per_s"] =
      benchmark::Counter(steps_done * it, benchmark::Counter::kIsRate);
  state.counters["rhs_evals_per_s"] = benchmark::Counter(rhs * it, benchmark::Counter::kIsRate);
  state.counters["s_per_system"] =
      benchmark::Counter(dn * it, benchmark::Counter::kIsRate | benchmark::Counter::kInvert);
  // What the copies cost on top of the integration (pageable host memory).
  state.counters["kernel_fraction"] = wall > 0.0 ? kernel / wall : 0.0;
  state.counters["kernel_system_steps_per_s"] = kernel > 0.0 ? steps_done * it / kernel : 0.0;
  // The kernel's time over each system's mean count of steps: at n = 1 the latency of one
  // step of one system alone on the card, the chain that a small scene's bubble phases wait
  // for (docs/performance.md).
  state.counters["kernel_s_per_step"] = steps_done > 0.0 ? kernel * dn / (steps_done * it) : 0.0;
}

// The roofline's ceilings (gpu/hardware.hpp), reported beside the batches.
void fp64_fma_rate(benchmark::State& state) {
  gpu::MeasuredRate r{};
  for (auto _ : state) {
    r = gpu::measure_fp64_fma_rate();
    state.SetIterationTime(r.seconds);
  }
  state.counters["fp64_flop_per_s"] = r.per_second;
}

void copy_bandwidth(benchmark::State& state) {
  const auto bytes = static_cast<std::size_t>(state.range(0));
  gpu::MeasuredRate r{};
  for (auto _ : state) {
    r = gpu::measure_copy_bandwidth(bytes);
    state.SetIterationTime(r.seconds);
  }
  state.counters["bytes_per_s"] = r.per_second;
}

/// One latency of gpu/hardware.hpp, measure(the benchmark's argument).
void latency(benchmark::State& state, gpu::MeasuredLatency (*measure)(long)) {
  gpu::MeasuredLatency l{};
  for (auto _ : state) {
    l = measure(state.range(0));
    state.SetIterationTime(l.seconds);
  }
  state.counters["cycles"] = l.cycles;
  state.counters["seconds"] = l.seconds;
}

gpu::MeasuredLatency cluster_barrier(long blocks) {
  return gpu::measure_cluster_barrier_latency(static_cast<int>(blocks));
}
gpu::MeasuredLatency dependent_load(long bytes) {
  return gpu::measure_dependent_load_latency(static_cast<std::size_t>(bytes));
}

gpu::MeasuredLatency fp64_chain(long op) {
  return gpu::measure_fp64_chain_latency(static_cast<gpu::Fp64Chain>(op));
}

}  // namespace

int register_gpu_ode_benchmarks() {
  if (gpu::device_count() == 0) {
    std::fprintf(stderr, "bench ode: no CUDA device, the ode_batch_gpu benchmarks are left out\n");
    return 0;
  }
  // The settings of the CPU table that reach 1e-6 in R, and one looser for each method.
  struct Setting {
    ode::Method method;
    double rtol;
    long steps;
  };
  const Setting settings[] = {{ode::Method::dopri5, 1e-6, 0},
                              {ode::Method::dopri5, 1e-9, 0},
                              {ode::Method::rosenbrock, 1e-6, 0},
                              {ode::Method::rosenbrock, 1e-8, 0},
                              {ode::Method::rk4, 0.0, 10000}};
  int count = 0;
  for (const Setting& s : settings)
    for (long n : {1L, 1000L, 10000L, 100000L, 1000000L, 10000000L}) {
      const std::string method(ode::method_name(s.method));
      char name[128];
      if (s.steps > 0)
        std::snprintf(name, sizeof name, "ode_batch_gpu/%s/steps:%ld/n:%ld", method.c_str(),
                      s.steps, n);
      else
        std::snprintf(name, sizeof name, "ode_batch_gpu/%s/rtol:%.0e/n:%ld", method.c_str(), s.rtol,
                      n);
      benchmark::RegisterBenchmark(name, ode_batch_gpu, s.method, s.rtol, n, s.steps)
          ->Unit(benchmark::kMillisecond)
          ->UseManualTime();
      ++count;
    }
  benchmark::RegisterBenchmark("gpu_limits/fp64_fma", fp64_fma_rate)
      ->Iterations(3)
      ->Unit(benchmark::kMillisecond)
      ->UseManualTime();
  benchmark::RegisterBenchmark("gpu_limits/copy_d2d", copy_bandwidth)
      ->Arg(1L << 28)
      ->Arg(1L << 30)
      ->Iterations(3)
      ->Unit(benchmark::kMillisecond)
      ->UseManualTime();
  // The latencies below a small scene's step (gpu/hardware.hpp): the cluster's barrier in the
  // seed's cluster of 8 blocks and in the largest, and a load that misses L1 in a table that
  // fits in L2 (4 MiB, like the seed layer's arrays) and in one that does not (1 GiB).
  const struct {
    const char* name;
    gpu::MeasuredLatency (*measure)(long);
    long args[2];
  } latencies[] = {{"gpu_limits/cluster_barrier", cluster_barrier, {8, 16}},
                   {"gpu_limits/dependent_load", dependent_load, {1L << 22, 1L << 30}}};
  for (const auto& l : latencies)
    benchmark::RegisterBenchmark(l.name, latency, l.measure)
        ->Arg(l.args[0])
        ->Arg(l.args[1])
        ->Iterations(3)
        ->Unit(benchmark::kMicrosecond)
        ->UseManualTime();
  // The links of a bubble stage's chain of arithmetic, one thread alone (gpu/hardware.hpp).
  for (int op = 0; op < 6; ++op) {
    const std::string name = std::string("gpu_limits/fp64_chain/") + gpu::fp64_chain_names[op];
    benchmark::RegisterBenchmark(name.c_str(), latency, fp64_chain)
        ->Arg(op)
        ->Iterations(3)
        ->Unit(benchmark::kMicrosecond)
        ->UseManualTime();
  }
  return count + 13;
}

}  // namespace bubbly
