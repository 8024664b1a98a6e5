// The whole coupled step resident on the GPU (gpu/layer_resident.hpp) against the CPU
// operators on the same scene: the reference is the CPU's composition of the same laws
// (SphHydro, ThreeStageClosure, GasPhaseOperator) on another processor. The kernels are the
// ones built with -fmad=false: the host code (baseline x86-64) has no fused multiply-add, so
// both evaluate the same expressions in the same roundings, and the neighbours are summed in
// the same order (the (cell, index) order of the CPU's cell list). What differs is the device's
// exp, log and pow (within an ulp of glibc's; CUDA C Programming Guide, "Mathematical
// Functions", double precision) and, with an adaptive integrator, a step decision that such an
// ulp may tip. tests/test_resident_layer.cpp checks the same phases on the host to the bit;
// this test checks the CUDA mechanics (barriers, memory, atomics). Exits 77 (ctest: skipped)
// where there is no device.
#include <fmt/format.h>

#include <catch2/catch.hpp>
#include <cstdio>
#include <cstdlib>
#include <string>
#include <vector>

#include "framework/resident_layer.hpp"
#include "gpu/device.hpp"
#include "support.hpp"

using namespace bubbly;

namespace {

void require_device() {
  if (gpu::device_count() == 0) {
    std::printf("no CUDA device: skipped\n");
    std::exit(77);
  }
}

Scene seed(double spacing, double t_end, const std::vector<std::string>& more = {}) {
  return test::scene_from(test::seed_layer(spacing, t_end, "three_stage"), more);
}

/// max |f_gpu - f_cpu| / max |f_cpu| for each field, the largest; printed per field.
double difference(ParticleSimulation& gpu, ParticleSimulation& cpu,
                  const std::vector<std::string>& fields) {
  double worst = 0.0;
  for (const auto& f : fields) {
    const double d = test::relative_difference(test::concatenated_fields(gpu.store(), {f}),
                                               test::concatenated_fields(cpu.store(), {f}), 1);
    std::printf("  %-6s %.3g\n", f.c_str(), d);
    worst = std::max(worst, d);
  }
  return worst;
}

}  // namespace

TEST_CASE("gpu sph: the seed scene's first 1000 steps with fixed bubble steps match the CPU",
          "[gpu][sph]") {
  require_device();
  // rk4 with a fixed step: no step decision can tip, so the difference is round-off (the
  // device's transcendental functions) carried over 1000 steps.
  const Scene scene =
      seed(5e-5, 1e-2, {"integrator.integrator=\"rk4\"", "integrator.fixed_step=2e-10"});
  ParticleSimulation cpu(scene), gpu(scene);
  gpu.use_device_layer(false);
  cpu.run_quiet(1000);
  gpu.run_quiet(1000);
  REQUIRE(gpu.scheduler().steps() == 1000);
  std::printf("rk4, 1000 steps to t = %.4g s (CPU %.4g s):\n", gpu.scheduler().time(),
              cpu.scheduler().time());
  CHECK(difference(gpu, cpu, {"p", "v", "R"}) <= 1e-12);
  CHECK(difference(gpu, cpu, {"x", "rho", "Rdot"}) <= 1e-12);
}

TEST_CASE("gpu sph: Verlet steps, 1000 of them with fixed bubble steps, match the CPU",
          "[gpu][sph]") {
  require_device();
  // Two sweeps a step, each after a barrier of its own: the check that no phase reads a rate
  // the other sweep is writing.
  const Scene scene = seed(5e-5, 1e-2,
                           {"integrator.integrator=\"rk4\"", "integrator.fixed_step=2e-10",
                            "sph.time_integrator=\"verlet\"", "sph.cfl=1"});
  ParticleSimulation cpu(scene), gpu(scene);
  gpu.use_device_layer(false);
  cpu.run_quiet(1000);
  gpu.run_quiet(1000);
  REQUIRE(gpu.scheduler().steps() == 1000);
  std::printf("Verlet, rk4, 1000 steps to t = %.4g s:\n", gpu.scheduler().time());
  CHECK(difference(gpu, cpu, {"p", "v", "R", "x", "rho", "Rdot"}) <= 1e-12);
}

TEST_CASE("gpu sph: a layer on a cooperative grid (more than 8192 particles) matches the CPU",
          "[gpu][sph]") {
  require_device();
  // 20000 particles: above gpu::grid_threshold, so the phases are separated by grid-wide
  // syncs and reduced through the rotating slots (GridExec), not one block's barriers.
  for (const char* integrator : {"predictor_corrector", "verlet"}) {
    const Scene scene = seed(2.5e-6, 1e-2,
                             {"integrator.integrator=\"rk4\"", "integrator.fixed_step=2e-10",
                              fmt::format("sph.time_integrator=\"{}\"", integrator)});
    ParticleSimulation cpu(scene), gpu(scene);
    REQUIRE(cpu.store().size() > 8192);
    gpu.use_device_layer(false);
    cpu.run_quiet(200);
    gpu.run_quiet(200);
    REQUIRE(gpu.scheduler().steps() == 200);
    std::printf("%s, %zu particles on a grid, 200 steps:\n", integrator, cpu.store().size());
    INFO(integrator);
    CHECK(difference(gpu, cpu, {"p", "v", "R", "x", "rho", "Rdot"}) <= 1e-12);
  }
}

TEST_CASE(
    "gpu sph: the seed scene's first 1000 steps with dopri5 match the CPU within its "
    "tolerance",
    "[gpu][sph]") {
  require_device();
  const Scene scene = seed(5e-5, 1e-2, {"integrator.rtol=1e-8"});
  ParticleSimulation cpu(scene), gpu(scene);
  gpu.use_device_layer(false);
  cpu.run_quiet(1000);
  gpu.run_quiet(1000);
  std::printf("dopri5 rtol 1e-8, 1000 steps:\n");
  // Where an ulp tips a step decision of one bubble, its R moves by the integrator's local
  // error, which the controller keeps below rtol (1e-8) per step; ten times that is allowed
  // for its spread through the hydrodynamics over the rest of the 1000 steps.
  CHECK(difference(gpu, cpu, {"p", "v", "R"}) <= 1e-7);
}

TEST_CASE("gpu sph: stages 1 -> 2 -> 3 at L/100 to 0.7 ms on the device as on the CPU",
          "[gpu][sph]") {
  require_device();
  // The steps the hydrodynamics alone bounds, as in tests/test_resident_layer.cpp's run of the
  // same stages (at L/100 the bubbles' bound of the step would set them).
  const Scene scene = seed(5e-4, 7e-4, {"dt_out=1e-6", "bubble.ring_phase=0"});
  ParticleSimulation cpu(scene), gpu(scene);
  gpu.use_device_layer(false);
  test::SumsRecorder cpu_sums(cpu), gpu_sums(gpu);
  cpu.run_quiet(-1, &cpu_sums);
  gpu.run_quiet(-1, &gpu_sums);
  CHECK(gpu.scheduler().time() == cpu.scheduler().time());
  const auto& rows_cpu = cpu.events()->rows;
  const auto& rows_gpu = gpu.events()->rows;
  std::printf("L/100 to 0.7 ms: %ld steps (CPU %ld), %zu stage changes (CPU %zu)\n",
              gpu.scheduler().steps(), cpu.scheduler().steps(), rows_gpu.size(), rows_cpu.size());
  // The same particles change stage in the same order (the rows' particle and stages).
  REQUIRE(rows_gpu.size() == rows_cpu.size());
  auto key = [](const std::string& row) {
    const auto a = row.find(','), b = row.find(',', row.find(',', row.find(',', a + 1) + 1) + 1);
    return row.substr(a, b - a);
  };
  for (std::size_t k = 0; k < rows_cpu.size(); ++k) CHECK(key(rows_gpu[k]) == key(rows_cpu[k]));
  CHECK(difference(gpu, cpu, {"p", "v", "R", "K"}) <= 1e-6);
  // The momentum and energy series, taken from the fields the device hands back at each
  // output time.
  REQUIRE(gpu_sums.rows.size() == cpu_sums.rows.size());
  const std::size_t last = cpu_sums.rows.size() - 1;
  const double E = cpu_sums.energy(last), mom = cpu_sums.value(last, "momentum");
  CHECK(std::abs(gpu_sums.energy(last) - E) <= 1e-6 * std::abs(E));
  CHECK(std::abs(gpu_sums.value(last, "momentum") - mom) <= 1e-6 * std::abs(mom));
}

TEST_CASE("gpu sph: backend = cuda runs the resident layer", "[gpu][sph]") {
  require_device();
  ParticleSimulation sim(seed(5e-4, 2e-5, {"backend=\"cuda\""}));
  REQUIRE(sim.resident_layer() != nullptr);
  sim.run_quiet();
  CHECK(sim.scheduler().time() == 2e-5);
  CHECK(sim.resident_layer()->run_seconds() > 0.0);
}

TEST_CASE("gpu sph: an ensemble of layers in one launch, each as on the CPU alone",
          "[gpu][sph][ensemble]") {
  require_device();
  std::vector<Scene> scenes;
  for (int k = 0; k < 8; ++k)
    scenes.push_back(seed(5e-4, 5e-5,
                          {fmt::format("sph.p_initial={:.17g}", 101325.0 * (100 + 10 * k)),
                           "integrator.integrator=\"rk4\"", "integrator.fixed_step=2e-9"}));
  LayerEnsemble ensemble(scenes, ResidentLayer::Where::device, false);
  ensemble.run();
  for (std::size_t k = 0; k < scenes.size(); ++k) {
    ParticleSimulation alone(scenes[k]);
    alone.run_quiet();
    INFO("member " << k);
    CHECK_FALSE(ensemble.failed(k));
    CHECK(ensemble.time(k) == alone.scheduler().time());
    CHECK(difference(ensemble.member(k), alone, {"p", "v", "R"}) <= 1e-12);
  }
}
