// backend = "cuda" in a scene: the whole coupled step resident on the GPU (the production
// kernels, fused multiply-adds on) against the same scene on the CPU (the reference: the CPU
// operators on another processor), and the refusals that need no device. Tests that need a device exit with 77
// (ctest: skipped) where there is none.
#include <algorithm>
#include <catch2/catch.hpp>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <stdexcept>
#include <string>

#include "framework/errors.hpp"
#include "framework/log.hpp"
#include "gpu/device.hpp"
#include "support.hpp"

using namespace bubbly;

namespace {

constexpr double length = 0.05, p1 = 1.519875e7;

/// The seed layer at L/200 to 5 us (the decompression wave 7.6 mm into the layer, the bubbles
/// there grown and ringing), dopri5 at rtol 1e-8.
Scene seed_scene(const std::string& backend, const std::vector<std::string>& more = {}) {
  std::vector<std::string> overrides{"backend=\"" + backend + "\"", "integrator.rtol=1e-8"};
  overrides.insert(overrides.end(), more.begin(), more.end());
  return test::scene_from(test::seed_layer(length / 200, 5e-6, "three_stage"), overrides);
}

/// The SceneError's text, or "" when the scene is accepted.
std::string refusal(const Scene& scene) {
  try {
    builtin_registry().build(scene, Log(Log::Level::warning));
  } catch (const SceneError& e) {
    return e.what();
  } catch (const std::runtime_error&) {
    return "";  // accepted by the scene checks; stopped later (no device)
  }
  return "";
}

bool contains(const std::string& s, const std::string& part) {
  return s.find(part) != std::string::npos;
}

}  // namespace

TEST_CASE("gpu: backend = cuda is refused where the GPU would run nothing", "[gpu][scene]") {
  // Scene checks only: no device needed.
  const std::string cvode = refusal(seed_scene("cuda", {"integrator.integrator=\"cvode\""}));
  CHECK(contains(cvode, "key 'integrator.integrator'"));
  CHECK(contains(cvode, "cvode runs on the CPU only"));
  const std::string frozen = refusal(seed_scene("cuda", {"bubble.coupling=\"frozen_pressure\""}));
  CHECK(contains(frozen, "key 'bubble.coupling'"));
  const std::string liquid =
      refusal(test::scene_from(test::seed_liquid_layer(length / 100, 1e-6), {"backend=\"cuda\""}));
  CHECK(contains(liquid, "key 'backend'"));
  CHECK(contains(liquid, "integrates the bubbles of SPH scenes"));
  CHECK(refusal(seed_scene("cuda")).empty());
  // With gas-phase laws the bubbles go to the GPU and the hydrodynamics stays on the CPU, so
  // the resident layer's limits do not apply; the bubble batch's do.
  const std::string henry = "bubble.laws=[\"henry\"]";
  CHECK(refusal(seed_scene("cuda", {henry})).empty());
  CHECK(refusal(seed_scene("cuda", {henry, "sph.time_integrator=\"verlet\""})).empty());
  CHECK(contains(refusal(seed_scene("cuda", {henry, "integrator.integrator=\"cvode\""})),
                 "cvode runs on the CPU only"));
}

TEST_CASE("gpu: backend = cuda takes the device, or stops with a clear message without one",
          "[gpu][scene]") {
  // Either way a check, rather than a skip: this binary is also run whole on the device.
  if (gpu::device_count() > 0) {
    CHECK_NOTHROW(ParticleSimulation(seed_scene("cuda")));
    return;
  }
  try {
    ParticleSimulation sim(seed_scene("cuda"));
    FAIL("no exception without a device");
  } catch (const std::runtime_error& e) {
    CHECK(std::string(e.what()) == "backend = \"cuda\": no CUDA device found");
  }
}

TEST_CASE("gpu: the coupled seed layer with backend = cuda agrees with the CPU run",
          "[gpu][coupled]") {
  if (gpu::device_count() == 0) {
    std::printf("no CUDA device: skipped\n");
    std::exit(77);
  }
  ParticleSimulation cpu(seed_scene("cpu")), gpu(seed_scene("cuda"));
  cpu.run_quiet();
  gpu.run_quiet();
  // Both end at t_end; their step counts may differ only if round-off tips the last step.
  REQUIRE(gpu.scheduler().time() == cpu.scheduler().time());
  const std::size_t n = cpu.store().size();
  const double *R_c = cpu.store().data("R"), *R_g = gpu.store().data("R");
  const double *p_c = cpu.store().data("p"), *p_g = gpu.store().data("p");
  const double *v_c = cpu.store().data("v"), *v_g = gpu.store().data("v");
  double dR = 0.0, dp = 0.0, dv = 0.0, R_max = 0.0;
  for (std::size_t i = 0; i < n; ++i) {
    dR = std::max(dR, std::fabs(R_g[i] - R_c[i]) / R_c[i]);
    dp = std::max(dp, std::fabs(p_g[i] - p_c[i]) / p1);
    dv = std::max(dv, std::fabs(v_g[i] - v_c[i]));
    R_max = std::max(R_max, R_c[i]);
  }
  std::printf(
      "%zu particles, %ld steps (CPU %ld): largest R %.4g m; GPU - CPU: %.3g in R (relative), "
      "%.3g in p (relative to p1), %.3g m/s in v\n",
      n, gpu.scheduler().steps(), cpu.scheduler().steps(), R_max, dR, dp, dv);
  // The wave has reached the bubbles near the free boundary: they have grown.
  CHECK(R_max > 2.0 * 5e-6);
  // The same integrator with the same controller on both: they differ by round-off unless a
  // step decision tips, and then by less than the integrator's global error at rtol 1e-8
  // (5e-6 relative in R over 10 us, docs/performance.md); the hydrodynamics carries the
  // difference into p at the same relative size.
  CHECK(dR <= 1e-6);
  CHECK(dp <= 1e-6);
}

TEST_CASE("gpu: the coupled layer with Henry's law on the GPU agrees with the CPU run",
          "[gpu][coupled][gas_laws]") {
  if (gpu::device_count() == 0) {
    std::printf("no CUDA device: skipped\n");
    std::exit(77);
  }
  // The seed layer with the bubbles' gas diffusing (D = 1e-6 m^2/s, so that it moves in 5 us):
  // y = (R, R', m, c) per particle, integrated by the kernel of the Henry system.
  const std::vector<std::string> henry{"bubble.laws=[\"henry\"]", "henry.D=1e-6"};
  ParticleSimulation cpu(seed_scene("cpu", henry)), gpu(seed_scene("cuda", henry));
  cpu.run_quiet();
  gpu.run_quiet();
  REQUIRE(gpu.scheduler().time() == cpu.scheduler().time());
  const std::size_t n = cpu.store().size();
  double dR = 0.0, dm = 0.0, dc = 0.0, grown = 0.0;
  for (const char* field : {"R", "m_gas", "c_dissolved"}) {
    const double *a = cpu.store().data(field), *b = gpu.store().data(field);
    double d = 0.0;
    for (std::size_t i = 0; i < n; ++i) d = std::max(d, std::fabs(b[i] / a[i] - 1.0));
    (std::string(field) == "R" ? dR : std::string(field) == "m_gas" ? dm : dc) = d;
  }
  const double* m = cpu.store().data("m_gas");
  const double m_least = *std::min_element(m, m + n);
  for (std::size_t i = 0; i < n; ++i) grown = std::max(grown, m[i] / m_least);
  std::printf(
      "Henry layer, GPU - CPU: %.3g in R, %.3g in m_gas, %.3g in c_dissolved; largest "
      "gas mass %.4g times the least\n",
      dR, dm, dc, grown);
  // As for the layer without laws: round-off, or a tipped step within the global error.
  CHECK(grown > 1.01);
  CHECK(dR <= 1e-6);
  CHECK(dm <= 1e-6);
  CHECK(dc <= 1e-6);
}
