// The GPU bubble batch (gpu/ode_batch.hpp) against the CPU batch (solvers/batch.hpp). The
// reference is the CPU integrator: the same single-system code, compiled by another compiler
// for another processor with its own libm, run by another driver loop (OpenMP over systems
// instead of one device thread per system). This binary links bubbly_gpu_nofma, the kernels
// built without fused multiply-adds, so that fixed steps agree to round-off (see the test).
// Every test that needs a device exits with 77 (ctest: skipped) where there is none.
#include <algorithm>
#include <catch2/catch.hpp>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <iostream>
#include <random>
#include <stdexcept>
#include <string>
#include <vector>

#include "gpu/device.hpp"
#include "gpu/hardware.hpp"
#include "gpu/ode_batch.hpp"
#include "physics/gas_laws.hpp"
#include "physics/ikw_particle.hpp"
#include "solvers/batch.hpp"

using namespace bubbly;
using ode::Method;
using ode::Status;

namespace {

void require_device() {
  if (gpu::device_count() == 0) {
    std::printf("no CUDA device: skipped\n");
    std::exit(77);
  }
}

const IkwParams params;
const double rho1 = ikw_initial_density(params);
const IkwParticleSystem medium = IkwParticleSystem::make(params, rho1);

/// Frozen densities around the seed's: rho1 (lo ... lo + width), the bubbles growing below rho1
/// and shrinking above it.
std::vector<double> densities(long n, double lo = 0.99, double width = 0.015) {
  std::vector<double> rho(static_cast<size_t>(n));
  for (long i = 0; i < n; ++i)
    rho[static_cast<size_t>(i)] =
        rho1 * (lo + width * static_cast<double>(i) / static_cast<double>(std::max(1L, n - 1)));
  return rho;
}

/// The densities one ulp up: the CPU batch at these is the CPU's own spread under round-off,
/// the yardstick for a GPU run whose exp, log and pow differ from glibc's by an ulp or two.
std::vector<double> one_ulp_up(std::vector<double> rho) {
  for (double& r : rho) r = std::nextafter(r, 2.0 * r);
  return rho;
}

/// n systems of a gas-law composition, each at its initial state with the bubble at rest
/// at R0, component-major (stride n).
template <class S>
std::vector<double> at_rest(const S& sys, long n) {
  std::vector<double> y(static_cast<size_t>(S::size * n));
  double y0[S::size];
  sys.initial_state(params.R0, 0.0, y0);
  for (int k = 0; k < S::size; ++k) std::fill(y.begin() + k * n, y.begin() + (k + 1) * n, y0[k]);
  return y;
}

/// The CPU batch of the systems sys.at_density(rho[i]) over [0, t1] from the states in y
/// (component-major), each estimating its first step.
template <class S>
ode::BatchResult on_cpu_batch(Method m, const S& sys, const std::vector<double>& rho, double t1,
                              const ode::Tolerances<S::size>& tol, const ode::StepControl& ctl,
                              std::vector<double>& y) {
  std::vector<double> h(rho.size(), 0.0);
  return ode::integrate_batch(
      m, [&](long i) { return sys.at_density(rho[static_cast<size_t>(i)]); },
      static_cast<long>(rho.size()), 0.0, t1, {y.data(), 0, h.data(), nullptr}, tol, ctl, 2);
}

/// Every bubble at rest at R0: y = (R0 ..., 0 ...), stride n.
std::vector<double> at_rest(long n) {
  std::vector<double> y(static_cast<size_t>(2 * n), 0.0);
  std::fill(y.begin(), y.begin() + n, params.R0);
  return y;
}

struct Run {
  std::vector<double> y, h;
  std::vector<Status> status;
  ode::BatchResult result;
};

Run on_cpu(Method m, const std::vector<double>& rho, double t1, const ode::Tolerances<2>& tol,
           const ode::StepControl& ctl) {
  const long n = static_cast<long>(rho.size());
  Run r{at_rest(n), std::vector<double>(rho.size(), 0.0), std::vector<Status>(rho.size()), {}};
  r.result = ode::integrate_batch(
      m, [&](long i) { return medium.at_density(rho[static_cast<size_t>(i)]); }, n, 0.0, t1,
      {r.y.data(), 0, r.h.data(), r.status.data()}, tol, ctl, 2);
  return r;
}

Run on_gpu(gpu::GpuBubbleBatch& batch, Method m, const std::vector<double>& rho, double t1,
           const ode::Tolerances<2>& tol, const ode::StepControl& ctl) {
  const long n = static_cast<long>(rho.size());
  Run r{at_rest(n), std::vector<double>(rho.size(), 0.0), {}, {}};
  r.status.assign(rho.size(), Status::solver_error);  // every entry must be written
  r.result = batch.integrate(m, medium, rho.data(), n, 0.0, t1,
                             {r.y.data(), 0, r.h.data(), r.status.data()}, tol, ctl);
  return r;
}

/// Largest difference between two runs: R relative per system, R' relative to the largest
/// |R'| of the batch (it passes through zero).
struct Difference {
  double R = 0.0, Rdot = 0.0;
};
Difference difference(const Run& a, const Run& b, const std::vector<long>& skip = {}) {
  const long n = static_cast<long>(a.h.size());
  double vmax = 0.0;
  for (long i = 0; i < n; ++i) vmax = std::max(vmax, std::fabs(b.y[static_cast<size_t>(n + i)]));
  Difference d;
  for (long i = 0; i < n; ++i) {
    if (std::find(skip.begin(), skip.end(), i) != skip.end()) continue;
    const auto k = static_cast<size_t>(i);
    d.R = std::max(d.R, std::fabs(a.y[k] - b.y[k]) / std::fabs(b.y[k]));
    d.Rdot = std::max(d.Rdot, std::fabs(a.y[k + n] - b.y[k + n]) / vmax);
  }
  return d;
}

ode::Tolerances<2> tolerances(double rtol) { return {rtol, {rtol * params.R0, rtol}}; }

}  // namespace

TEST_CASE("gpu: the device's reciprocal of a normal number is the host's division, to the bit",
          "[gpu][ode]") {
  require_device();
  // normal_reciprocal (physics/host_device.hpp) leaves out the division's range test and slow
  // path; what it keeps must round as IEEE 754 division does (the host's, the reference), for
  // every x of its range, |x| in [2^-1022, 2^1022): mantissa patterns that stress the last
  // place at exponents across the range, 1e7 random doubles over it, and the radii and 1 - K
  // of the bubbles.
  std::vector<double> x;
  const double mantissas[] = {1.0,
                              1.0 + 0x1p-52,
                              2.0 - 0x1p-52,
                              1.5,
                              1.5 - 0x1p-52,
                              1.0 + 0x1p-26,
                              1.0 + 0x1p-26 + 0x1p-52,
                              1.9999999,
                              1.3333333333333333,
                              1.1428571428571428,
                              1.6180339887498949};
  for (int e = -1021; e <= 1021; e += 3)
    for (const double m : mantissas) {
      x.push_back(std::ldexp(m, e));
      x.push_back(-std::ldexp(m, e));
    }
  std::mt19937_64 random(20261225);
  std::uniform_int_distribution<std::uint64_t> mantissa(0, (std::uint64_t{1} << 52) - 1);
  std::uniform_int_distribution<std::uint64_t> exponent(2, 2044);  // 2^-1021 ... 2^1021
  for (int k = 0; k < 10000000; ++k) {
    const std::uint64_t bits =
        (exponent(random) << 52) | mantissa(random) | (k % 2 == 0 ? 0 : std::uint64_t{1} << 63);
    double v;
    std::memcpy(&v, &bits, sizeof v);
    x.push_back(v);
  }
  std::uniform_real_distribution<double> unit(0.0, 1.0);
  for (int k = 0; k < 1000000; ++k) {
    x.push_back(1e-8 * std::pow(1e6, unit(random)));  // radii, 10 nm ... 1 cm
    x.push_back(1.0 - unit(random));                  // 1 - K in (0, 1]
  }
  std::vector<double> r(x.size());
  gpu::device_normal_reciprocals(x.data(), r.data(), x.size());
  std::size_t differ = 0, first = x.size();
  for (std::size_t k = 0; k < x.size(); ++k) {
    const double want = 1.0 / x[k];
    if (std::memcmp(&want, &r[k], sizeof want) != 0) {
      ++differ;
      if (first == x.size()) first = k;
    }
  }
  INFO("values: " << x.size() << ", first that differs: " << (first < x.size() ? x[first] : 0.0));
  CHECK(differ == 0);
}

TEST_CASE("gpu: the device's quotient of normal numbers is the host's division, to the bit",
          "[gpu][ode]") {
  require_device();
  // normal_quotient (physics/host_device.hpp), the division's fast path without its range
  // tests, over its range: a = 0 or |a| and |b| in [2^-500, 2^500]. Random pairs of every
  // exponent and sign there; quotients near 1 (a and b a few units apart, where the last place
  // is a tie to break); powers of 2; and the pairs of the callers (densities over 1 - K and
  // over rho0, sound speeds over 1 - K, errors over their scales, steps over factors).
  std::vector<double> a, b;
  std::mt19937_64 random(20261226);
  std::uniform_int_distribution<std::uint64_t> mantissa(0, (std::uint64_t{1} << 52) - 1);
  std::uniform_int_distribution<int> exponent(-500, 499);
  const auto draw = [&] {
    const std::uint64_t bits = mantissa(random) | (std::uint64_t{1023} << 52);
    double m;
    std::memcpy(&m, &bits, sizeof m);
    return std::ldexp(random() % 2 ? m : -m, exponent(random));
  };
  for (int k = 0; k < 8000000; ++k) {
    a.push_back(draw());
    b.push_back(draw());
  }
  for (int k = 0; k < 1000000; ++k) {
    const double x = draw();
    a.push_back(std::nextafter(x, random() % 2 ? INFINITY : -INFINITY));
    b.push_back(k % 3 == 0 ? x : std::nextafter(x, random() % 2 ? INFINITY : -INFINITY));
  }
  for (int e = -500; e <= 500; ++e) {
    a.push_back(std::ldexp(1.0, e));
    b.push_back(3.0);
    a.push_back(0.0);
    b.push_back(std::ldexp(1.5, e));
  }
  std::uniform_real_distribution<double> unit(0.0, 1.0);
  for (int k = 0; k < 1000000; ++k) {
    a.push_back(1000.0 + 20.0 * unit(random));
    b.push_back(1.0 - 0.3 * unit(random));
    a.push_back(1e-12 * std::pow(1e8, unit(random)));
    b.push_back(0.2 + 9.8 * unit(random));
  }
  std::vector<double> q(a.size());
  gpu::device_normal_quotients(a.data(), b.data(), q.data(), a.size());
  std::size_t differ = 0, first = a.size();
  for (std::size_t k = 0; k < a.size(); ++k) {
    const double want = a[k] / b[k];
    if (std::memcmp(&want, &q[k], sizeof want) != 0) {
      ++differ;
      if (first == a.size()) first = k;
    }
  }
  INFO("pairs: " << a.size() << ", first that differs: " << (first < a.size() ? a[first] : 0.0)
                 << " / " << (first < a.size() ? b[first] : 0.0));
  CHECK(differ == 0);
}

TEST_CASE("gpu: cvode is refused on the device, the header-only methods accepted", "[gpu][ode]") {
  // No device needed: the check comes before any CUDA call.
  CHECK_THROWS_AS(gpu::require_device_method(Method::cvode), std::invalid_argument);
  try {
    gpu::require_device_method(Method::cvode);
  } catch (const std::invalid_argument& e) {
    CHECK(std::string(e.what()).find("\"cvode\" runs on the CPU only") != std::string::npos);
  }
  for (Method m : {Method::dopri5, Method::rosenbrock, Method::rk4})
    CHECK_NOTHROW(gpu::require_device_method(m));
}

TEST_CASE("gpu: fixed steps agree with the CPU batch to round-off", "[gpu][ode]") {
  require_device();
  gpu::GpuBubbleBatch batch;
  std::printf("device: %s\n", gpu::describe_device(batch.device()).c_str());
  // 1000 systems over 2 us (three ringing periods) in 1000 equal steps. Without fused
  // multiply-adds on either side the two evaluate the same operations in the same order; what
  // still differs is the device's exp and log against glibc's, by up to an ulp. The exponent
  // -3 gamma log R (about 50) amplifies an ulp of log R to about 50 ulp of p_g; perturbing both
  // exp and log by an ulp at random in two calls of three on the CPU (an upper bound on what a
  // libm difference can do) moves these runs by at most 3e-13 in R, 1.2e-13 in R'.
  const std::vector<double> rho = densities(1000);
  const double t1 = 2e-6;
  ode::StepControl ctl;
  ctl.fixed_step = t1 / 1000;
  for (Method m : {Method::dopri5, Method::rosenbrock, Method::rk4}) {
    INFO(ode::method_name(m));
    const Run cpu = on_cpu(m, rho, t1, tolerances(1e-6), ctl);
    const Run gpu = on_gpu(batch, m, rho, t1, tolerances(1e-6), ctl);
    REQUIRE(cpu.result.ok());
    REQUIRE(gpu.result.ok());
    const Difference d = difference(gpu, cpu);
    std::printf("%s, fixed steps: largest difference GPU - CPU %.3g in R, %.3g in R'\n",
                std::string(ode::method_name(m)).c_str(), d.R, d.Rdot);
    CHECK(d.R <= 1e-12);
    CHECK(d.Rdot <= 1e-12);
    // The same steps and evaluations: the counters are exact.
    CHECK(gpu.result.stats.steps == cpu.result.stats.steps);
    CHECK(gpu.result.stats.rejected == 0);
    CHECK(gpu.result.stats.rhs_evals == cpu.result.stats.rhs_evals);
    CHECK(gpu.result.stats.jac_evals == cpu.result.stats.jac_evals);
    CHECK(gpu.result.stats.lu_decompositions == cpu.result.stats.lu_decompositions);
    CHECK(gpu.h == cpu.h);  // fixed steps leave h alone
    CHECK(std::all_of(gpu.status.begin(), gpu.status.end(),
                      [](Status s) { return s == Status::ok; }));
  }
}

TEST_CASE("gpu: adaptive steps agree with the CPU batch within the integrator's accuracy",
          "[gpu][ode]") {
  require_device();
  gpu::GpuBubbleBatch batch;
  // 1000 systems over 10 us at rtol 1e-8, against the CPU batch at the same settings and a
  // tight CPU reference (dopri5 at rtol 1e-12). Both integrate with the same controller, so they
  // take the same steps unless an error estimate within round-off of 1 tips the other way;
  // either way GPU and CPU must differ by less than the CPU's own global error.
  const std::vector<double> rho = densities(1000);
  const double t1 = 1e-5;
  const Run ref = on_cpu(Method::dopri5, rho, t1, tolerances(1e-12), {});
  REQUIRE(ref.result.ok());
  for (Method m : {Method::dopri5, Method::rosenbrock}) {
    INFO(ode::method_name(m));
    const Run cpu = on_cpu(m, rho, t1, tolerances(1e-8), {});
    const Run cpu_ulp = on_cpu(m, one_ulp_up(rho), t1, tolerances(1e-8), {});
    const Run gpu = on_gpu(batch, m, rho, t1, tolerances(1e-8), {});
    REQUIRE(cpu.result.ok());
    REQUIRE(gpu.result.ok());
    const Difference d = difference(gpu, cpu), e_cpu = difference(cpu, ref),
                     e_gpu = difference(gpu, ref);
    std::printf(
        "%s, rtol 1e-8: GPU - CPU %.3g in R, %.3g in R'; error against the reference: CPU "
        "%.3g, GPU %.3g in R\n",
        std::string(ode::method_name(m)).c_str(), d.R, d.Rdot, e_cpu.R, e_gpu.R);
    CHECK(d.R <= e_cpu.R);
    CHECK(d.Rdot <= e_cpu.Rdot);
    CHECK(e_gpu.R <= 1.01 * e_cpu.R);
    const double steps = static_cast<double>(cpu.result.stats.steps);
    CHECK(static_cast<double>(gpu.result.stats.steps) == Approx(steps).epsilon(1e-3));
    CHECK(static_cast<double>(gpu.result.stats.rhs_evals) ==
          Approx(static_cast<double>(cpu.result.stats.rhs_evals)).epsilon(1e-3));
    // The step proposed for the next call, per system: within 1e-6, or within ten times what
    // an ulp of the density moves it by on the CPU. Rosenbrock's error estimate comes from a
    // linear solve with I - gamma h J and is a difference of two solutions at rtol 1e-8, so
    // its round-off, and the step it proposes, moves far more than dopri5's.
    for (size_t i = 0; i < rho.size(); i += 97) {
      const double spread = std::fabs(cpu_ulp.h[i] - cpu.h[i]);
      INFO("system " << i << ": h GPU " << gpu.h[i] << ", CPU " << cpu.h[i]
                     << ", CPU at one ulp up " << cpu_ulp.h[i]);
      CHECK(std::fabs(gpu.h[i] - cpu.h[i]) <= std::max(1e-6 * cpu.h[i], 10.0 * spread));
    }
  }
}

TEST_CASE("gpu: failing systems are flagged with index, time and status, the others untouched",
          "[gpu][ode]") {
  require_device();
  gpu::GpuBubbleBatch batch;
  // 64 systems (two warps) near the seed's density, which need fewer than 1000 step attempts
  // over 10 us at rtol 1e-6; with max_steps = 5000, three fail:
  //   a bubble compressed by 10% rings too fast (dopri5 needs 4e4 attempts): too_many_steps;
  //   a mixture at 1e-4 of the density puts the liquid in tension, the bubble grows, rebounds
  //   and collapses to R ~ 6e-9 m at 0.43 us: step_size_underflow;
  //   a NaN density: an inadmissible initial state, invalid_input at t = 0.
  const long n = 64, compressed = 5, stretched = 37, broken = 50;
  std::vector<double> rho = densities(n, 0.985, 0.01);
  std::vector<double> healthy_rho = rho;
  rho[compressed] = 1.1 * rho1;
  rho[stretched] = 1e-4 * rho1;
  rho[broken] = std::nan("");
  ode::StepControl ctl;
  ctl.max_steps = 5000;
  const auto tol = tolerances(1e-6);
  for (Method m : {Method::dopri5, Method::rosenbrock}) {
    INFO(ode::method_name(m));
    const Run cpu = on_cpu(m, rho, 1e-5, tol, ctl);
    const Run cpu_ulp = on_cpu(m, one_ulp_up(rho), 1e-5, tol, ctl);
    const Run gpu = on_gpu(batch, m, rho, 1e-5, tol, ctl);
    std::printf("%s: the CPU batch's failures, at one ulp up, then the GPU's\n",
                std::string(ode::method_name(m)).c_str());
    ode::print_failures(std::cout, cpu.result.failures);
    ode::print_failures(std::cout, cpu_ulp.result.failures);
    ode::print_failures(std::cout, gpu.result.failures);
    // The CPU decides which fail and why (rosenbrock runs out of steps on the stretched
    // mixture instead).
    REQUIRE(cpu.result.failures.size() >= 2);
    REQUIRE(gpu.result.failures.size() == cpu.result.failures.size());
    REQUIRE(cpu_ulp.result.failures.size() == cpu.result.failures.size());
    CHECK(gpu.result.stats.failures == cpu.result.stats.failures);
    std::vector<long> failed;
    for (size_t k = 0; k < cpu.result.failures.size(); ++k) {
      const ode::Failure &c = cpu.result.failures[k], &g = gpu.result.failures[k];
      failed.push_back(c.index);
      CHECK(g.index == c.index);
      CHECK(g.status == c.status);
      CHECK(gpu.status[static_cast<size_t>(g.index)] == c.status);
      // Where a system fails depends on every step before: a collapse to R ~ 6e-9 m, or the
      // last of 5000 attempts. The time is compared within ten times what an ulp of the
      // density moves it by on the CPU (or 1e-6 of it).
      const double spread = std::fabs(cpu_ulp.result.failures[k].t - c.t);
      INFO("system " << c.index << ": failed at " << g.t << " s on the GPU, " << c.t
                     << " s on the CPU, " << cpu_ulp.result.failures[k].t << " s at one ulp up");
      CHECK(std::fabs(g.t - c.t) <= std::max(1e-6 * c.t + 1e-15, 10.0 * spread));
    }
    CHECK(std::find(failed.begin(), failed.end(), compressed) != failed.end());
    CHECK(std::find(failed.begin(), failed.end(), broken) != failed.end());
    CHECK(gpu.status[broken] == Status::invalid_input);
    CHECK(gpu.status[compressed] == Status::too_many_steps);
    // The others: as if the failing systems were not there (each thread integrates its own
    // system: bit for bit on the device) and within tolerance of the CPU.
    for (long i : failed) healthy_rho[static_cast<size_t>(i)] = rho1 * 0.99;
    const Run alone = on_gpu(batch, m, healthy_rho, 1e-5, tol, ctl);
    REQUIRE(alone.result.ok());
    for (long i = 0; i < n; ++i) {
      if (std::find(failed.begin(), failed.end(), i) != failed.end()) continue;
      const auto k = static_cast<size_t>(i);
      CHECK(gpu.status[k] == Status::ok);
      CHECK(gpu.y[k] == alone.y[k]);
      CHECK(gpu.y[k + n] == alone.y[k + n]);
      CHECK(gpu.h[k] == alone.h[k]);
    }
    const Difference d = difference(gpu, cpu, failed);
    CHECK(d.R <= 1e-6);
    CHECK(d.Rdot <= 1e-6);
  }
}

TEST_CASE("gpu: layout, optional arrays and buffers kept between calls", "[gpu][ode]") {
  require_device();
  gpu::GpuBubbleBatch batch;
  const long n = 300, stride = 307;
  const std::vector<double> rho = densities(n);
  const auto tol = tolerances(1e-7);
  const double t1 = 2e-6;
  const Run packed = on_gpu(batch, Method::dopri5, rho, t1, tol, {});
  REQUIRE(packed.result.ok());
  CHECK(batch.capacity() == n);
  const gpu::BatchTiming& timing = batch.last_timing();
  std::printf("300 systems: upload %.3g s, kernel %.3g s, download %.3g s\n", timing.upload,
              timing.kernel, timing.download);
  CHECK(timing.kernel > 0.0);

  // A stride beyond the count leaves the padding alone; no status array is needed.
  std::vector<double> y(2 * stride, -7.0), h(n, 0.0);
  for (long i = 0; i < n; ++i) {
    y[static_cast<size_t>(i)] = params.R0;
    y[static_cast<size_t>(stride + i)] = 0.0;
  }
  auto r = batch.integrate(Method::dopri5, medium, rho.data(), n, 0.0, t1,
                           {y.data(), stride, h.data(), nullptr}, tol, {});
  REQUIRE(r.ok());
  for (long i = 0; i < n; ++i) {
    CHECK(y[static_cast<size_t>(i)] == packed.y[static_cast<size_t>(i)]);
    CHECK(y[static_cast<size_t>(stride + i)] == packed.y[static_cast<size_t>(n + i)]);
  }
  for (long i = n; i < stride; ++i) {
    CHECK(y[static_cast<size_t>(i)] == -7.0);
    CHECK(y[static_cast<size_t>(stride + i)] == -7.0);
  }
  CHECK(r.stats.steps == packed.result.stats.steps);

  // The step sizes carried into a second call are used (as on the CPU: fewer RHS evaluations
  // than estimating a first step), and no h array means every system estimates its own.
  std::vector<double> y2 = packed.y, h2 = packed.h;
  r = batch.integrate(Method::dopri5, medium, rho.data(), n, t1, 2 * t1,
                      {y2.data(), 0, h2.data(), nullptr}, tol, {});
  REQUIRE(r.ok());
  std::vector<double> y3 = packed.y;
  const auto r3 = batch.integrate(Method::dopri5, medium, rho.data(), n, t1, 2 * t1,
                                  {y3.data(), 0, nullptr, nullptr}, tol, {});
  REQUIRE(r3.ok());
  CHECK(r.stats.rhs_evals < r3.stats.rhs_evals);
  std::vector<double> yc = packed.y, hc = packed.h;
  const auto rc = ode::integrate_batch(
      Method::dopri5, [&](long i) { return medium.at_density(rho[static_cast<size_t>(i)]); }, n, t1,
      2 * t1, {yc.data(), 0, hc.data(), nullptr}, tol, {}, 1);
  CHECK(static_cast<double>(r.stats.steps) ==
        Approx(static_cast<double>(rc.stats.steps)).epsilon(1e-3));

  // A smaller batch reuses the buffers; a larger one grows them. The first systems give the
  // same answer whatever the batch around them.
  const std::vector<double> few(rho.begin(), rho.begin() + 50);
  const Run small = on_gpu(batch, Method::dopri5, few, t1, tol, {});
  CHECK(batch.capacity() == n);
  for (size_t i = 0; i < 50; ++i) {
    CHECK(small.y[i] == packed.y[i]);
    CHECK(small.y[50 + i] == packed.y[static_cast<size_t>(n) + i]);
  }
  const Run large = on_gpu(batch, Method::dopri5, densities(1000), t1, tol, {});
  REQUIRE(large.result.ok());
  CHECK(batch.capacity() == 1000);

  // An empty batch does nothing; cvode is refused before any copy.
  CHECK(batch.integrate(Method::dopri5, medium, nullptr, 0, 0.0, t1, {}, tol, {}).ok());
  CHECK_THROWS_AS(on_gpu(batch, Method::cvode, few, t1, tol, {}), std::invalid_argument);
}

TEST_CASE("gpu: a Henry-law batch agrees with the CPU batch, and conserves each particle's gas",
          "[gpu][ode][gas_laws]") {
  require_device();
  gpu::GpuBubbleBatch batch;
  // The seed's bubbles with Henry's law (physics/henry_diffusion.hpp), the liquid saturated at
  // 150 atm and a fast diffusivity so that gas moves within 2 us: y = (R, R', m, c), 1000
  // densities about rho1, the bubbles growing below it and taking up gas.
  GasLawParameters laws{};
  std::get<HenryDiffusion::Params>(laws).D = 1e-6;
  using Henry = BubbleSystem<HenryDiffusion>;
  const BubbleMedium medium_h = make_bubble_medium({"henry"}, params, laws, rho1);
  const Henry& sys = std::get<Henry>(medium_h);
  const std::vector<double> rho = densities(1000);
  const long n = static_cast<long>(rho.size());
  const double t1 = 2e-6;
  double scale[Henry::size];
  sys.scales(scale);
  double atol[Henry::size];
  for (int k = 0; k < Henry::size; ++k) atol[k] = 1e-8 * scale[k];
  ode::Tolerances<Henry::size> tol;
  tol.rtol = 1e-8;
  for (int k = 0; k < Henry::size; ++k) tol.atol[k] = atol[k];
  auto start = [&]() { return at_rest(sys, n); };
  const std::vector<double> rho_u = one_ulp_up(rho);
  const double M_l = sys.laws.head.liquid_mass();
  for (const bool fixed : {true, false}) {
    ode::StepControl ctl;
    if (fixed) ctl.fixed_step = t1 / 1000;
    for (Method m : {Method::dopri5, Method::rosenbrock, Method::rk4}) {
      if (!fixed && m == Method::rk4) continue;
      INFO(ode::method_name(m) << (fixed ? ", fixed steps" : ", adaptive"));
      std::vector<double> y_c = start(), y_g = start(), y_u = start(), h_g(rho.size(), 0.0);
      const ode::BatchResult rc = on_cpu_batch(m, sys, rho, t1, tol, ctl, y_c);
      REQUIRE(on_cpu_batch(m, sys, rho_u, t1, tol, ctl, y_u).ok());
      const ode::BatchResult rg =
          batch.integrate(m, medium_h, rho.data(), n, 0.0, t1, {y_g.data(), 0, h_g.data(), nullptr},
                          tol.rtol, atol, ctl);
      REQUIRE(rc.ok());
      REQUIRE(rg.ok());
      double dR = 0.0, dm = 0.0, dc = 0.0, gas = 0.0, grown = 0.0, uR = 0.0, um = 0.0, uc = 0.0;
      const double total0 = y_c[static_cast<size_t>(2 * n)] + M_l * y_c[static_cast<size_t>(3 * n)];
      for (long i = 0; i < n; ++i) {
        const auto k = static_cast<size_t>(i), N = static_cast<size_t>(n);
        dR = std::max(dR, std::fabs(y_g[k] / y_c[k] - 1.0));
        dm = std::max(dm, std::fabs(y_g[2 * N + k] / y_c[2 * N + k] - 1.0));
        dc = std::max(dc, std::fabs(y_g[3 * N + k] / y_c[3 * N + k] - 1.0));
        uR = std::max(uR, std::fabs(y_u[k] / y_c[k] - 1.0));
        um = std::max(um, std::fabs(y_u[2 * N + k] / y_c[2 * N + k] - 1.0));
        uc = std::max(uc, std::fabs(y_u[3 * N + k] / y_c[3 * N + k] - 1.0));
        gas = std::max(gas, std::fabs((y_g[2 * N + k] + M_l * y_g[3 * N + k]) / total0 - 1.0));
        grown = std::max(grown, y_g[2 * N + k] / sys.laws.head.m0);
      }
      std::printf(
          "Henry batch, %s%s: GPU - CPU %.3g in R, %.3g in m, %.3g in c (relative); "
          "gas grew up to %.4gx, conserved on the GPU to %.3g; the CPU at one ulp up: %.3g, "
          "%.3g, %.3g\n",
          std::string(ode::method_name(m)).c_str(), fixed ? ", fixed steps" : "", dR, dm, dc, grown,
          gas, uR, um, uc);
      CHECK(grown > 1.01);
      CHECK(gas < 1e-13);
      // Fixed steps: the same operations (no FMA on either side), an ulp of exp/log apart:
      // within 1e-12, or ten times what an ulp of the density makes of the run on the CPU.
      // (Rosenbrock's Jacobian is a forward difference over sqrt(eps) |y| here, which turns an
      // ulp of the right-hand side into sqrt(eps) ~ 1.5e-8 of the Jacobian: its runs differ by
      // ~1e-8 on the CPU itself.) Adaptive: a tipped step decision costs at most the global
      // error at rtol 1e-8.
      const auto bound = [&](double spread) {
        return fixed ? std::max(1e-12, 10.0 * spread) : 1e-6;
      };
      CHECK(dR <= bound(uR));
      CHECK(dm <= bound(um));
      CHECK(dc <= bound(uc));
    }
  }
}

TEST_CASE("gpu: every registered composition of gas laws integrates on the device as on the CPU",
          "[gpu][ode][gas_laws]") {
  require_device();
  gpu::GpuBubbleBatch batch;
  // Each line of physics/gas_laws.hpp's list, so that a law added there is checked on the
  // device without a test of its own: 256 densities about rho1 over 2 us, each integrator with
  // fixed steps and (dopri5, rosenbrock) adaptive ones, against the CPU batch. The yardstick is
  // the CPU's own spread: the same batch at densities one ulp up.
  GasLawParameters laws{};
  std::get<HenryDiffusion::Params>(laws).D = 1e-6;  // so that gas moves within the 2 us
  const std::vector<double> rho = densities(256), rho_u = one_ulp_up(rho);
  const long n = static_cast<long>(rho.size());
  const double t1 = 2e-6;
  int compositions = 0;
  const auto check_one = [&]<class S>() {
    ++compositions;
    const S sys = S::make(params, laws, rho1);
    const BubbleMedium medium{sys};
    std::string name;
    for (const auto& l : SystemLaws<S>::names()) name += (name.empty() ? "" : " + ") + l;
    if (name.empty()) name = "(none)";
    double scale[S::size], atol[S::size];
    sys.scales(scale);
    ode::Tolerances<S::size> tol;
    tol.rtol = 1e-8;
    for (int k = 0; k < S::size; ++k) tol.atol[k] = atol[k] = 1e-8 * scale[k];
    const auto start = [&]() { return at_rest(sys, n); };
    // max over the systems of |a - b| / max |b|, per component.
    const auto component_difference = [&](const std::vector<double>& a,
                                          const std::vector<double>& b, int k) {
      double d = 0.0, s = 0.0;
      for (long i = 0; i < n; ++i) {
        const auto j = static_cast<size_t>(k * n + i);
        d = std::max(d, std::fabs(a[j] - b[j]));
        s = std::max(s, std::fabs(b[j]));
      }
      return s > 0.0 ? d / s : d;
    };
    for (const bool fixed : {true, false}) {
      ode::StepControl ctl;
      if (fixed) ctl.fixed_step = t1 / 1000;
      for (Method m : {Method::dopri5, Method::rosenbrock, Method::rk4}) {
        if (!fixed && m == Method::rk4) continue;
        INFO(name << ", " << ode::method_name(m) << (fixed ? ", fixed steps" : ", adaptive"));
        std::vector<double> y_c = start(), y_u = start(), y_g = start(), h_g(rho.size(), 0.0);
        REQUIRE(on_cpu_batch(m, sys, rho, t1, tol, ctl, y_c).ok());
        REQUIRE(on_cpu_batch(m, sys, rho_u, t1, tol, ctl, y_u).ok());
        REQUIRE(batch
                    .integrate(m, medium, rho.data(), n, 0.0, t1,
                               {y_g.data(), 0, h_g.data(), nullptr}, tol.rtol, atol, ctl)
                    .ok());
        std::printf("%s, %s%s: GPU - CPU (CPU at one ulp up) per component:", name.c_str(),
                    std::string(ode::method_name(m)).c_str(), fixed ? ", fixed steps" : "");
        for (int k = 0; k < S::size; ++k) {
          const double d = component_difference(y_g, y_c, k),
                       spread = component_difference(y_u, y_c, k);
          std::printf(" %.3g (%.3g)", d, spread);
          INFO("component " << k << ": " << d << ", the CPU's spread " << spread);
          // Fixed steps: round-off, so within 1e-12 or ten times the CPU's own spread.
          // Adaptive: a tipped step decision costs at most the global error at rtol 1e-8.
          CHECK(d <= std::max(fixed ? 1e-12 : 1e-6, 10.0 * spread));
        }
        std::printf("\n");
      }
    }
  };
  [&]<class... Systems>(SystemList<Systems...>) {
    (check_one.template operator()<Systems>(), ...);
  }(RegisteredSystems{});
  CHECK(compositions == static_cast<int>(registered_compositions().size()));
}
