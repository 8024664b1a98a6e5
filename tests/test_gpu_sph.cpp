// The whole coupled step resident on the GPU (gpu/layer_resident.hpp) against the CPU
// operators on the same scene: the reference is the CPU's composition of the same laws
// (SphHydro, ThreeStageClosure, GasPhaseOperator) on another processor. The kernels are the
// ones built with -fmad=false: the host code (baseline x86-64) has no fused multiply-add, so
// both evaluate the same expressions in the same roundings, and the neighbours are summed in
// the same order (the (cell, index) order of the CPU's cell list). What differs is the device's
// exp, log and pow (within an ulp of glibc's; CUDA C Programming Guide, "Mathematical
// Functions", double precision) and, with an adaptive integrator, a step decision that such an
// ulp may tip. What such ulps make of a run is measured by the CPU itself: the same run with
// the initial pressure one ulp up (check_within_round_off). tests/test_resident_layer.cpp
// checks the same phases on the host to the bit;
// this test checks the CUDA mechanics (barriers, memory, atomics). Exits 77 (ctest: skipped)
// where there is no device.
#include <fmt/format.h>

#include <algorithm>
#include <catch2/catch.hpp>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <functional>
#include <memory>
#include <string>
#include <tuple>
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

/// The seed's initial pressure (or p_initial) moved by `ulps` ulps (test::ulps_away).
std::string ulps_away(int ulps, double p_initial = 1.519875e7) {
  return test::ulps_away(ulps, p_initial);
}
/// The same, one ulp up.
std::string one_ulp_up(double p_initial = 1.519875e7) { return ulps_away(1, p_initial); }

/// The yardstick for round-off: the CPU's own spread, its run against the same run with the
/// initial pressure one ulp away. The device's exp, log and pow differ from glibc's by an ulp
/// or two at every evaluation, so the GPU cannot be expected closer to the CPU than a run
/// disturbed once by an ulp is; it is required to be within `factor` times that (an ulp at
/// every step against one at the start), per field, plus an ulp of the field's scale. Prints
/// both differences per field.
/// With several runs one ulp away (`cpu_ulps`), the spread is the largest of theirs.
void check_within_round_off(ParticleSimulation& gpu, ParticleSimulation& cpu,
                            const std::vector<ParticleSimulation*>& cpu_ulps,
                            const std::vector<std::string>& fields, double factor = 10.0) {
  std::printf("  field  GPU - CPU  CPU(ulp) - CPU\n");
  for (const auto& f : fields) {
    const auto ref = test::concatenated_fields(cpu.store(), {f});
    const double d = test::relative_difference(test::concatenated_fields(gpu.store(), {f}), ref, 1);
    double spread = 0.0;
    for (ParticleSimulation* u : cpu_ulps)
      spread = std::max(
          spread, test::relative_difference(test::concatenated_fields(u->store(), {f}), ref, 1));
    std::printf("  %-6s %.3g  %.3g\n", f.c_str(), d, spread);
    INFO(f << ": GPU - CPU " << d << ", CPU's own spread " << spread);
    CHECK(d <= factor * spread + 2.2e-16);
  }
}
void check_within_round_off(ParticleSimulation& gpu, ParticleSimulation& cpu,
                            ParticleSimulation& cpu_ulp, const std::vector<std::string>& fields,
                            double factor = 10.0) {
  check_within_round_off(gpu, cpu, std::vector<ParticleSimulation*>{&cpu_ulp}, fields, factor);
}

/// The seed scene's first 1000 steps with `keys` on the device and on the CPU (and on the
/// CPU one ulp of the initial pressure away): the issue's criterion, p, v and R within
/// 1e-12, then every field within the CPU's own spread.
void check_first_1000_steps(const char* what, std::vector<std::string> keys) {
  const Scene scene = seed(5e-5, 1e-2, keys);
  keys.push_back(one_ulp_up());
  ParticleSimulation cpu(scene), gpu(scene), cpu_ulp(seed(5e-5, 1e-2, keys));
  gpu.use_device_layer(false);
  cpu.run_quiet(1000);
  gpu.run_quiet(1000);
  cpu_ulp.run_quiet(1000);
  REQUIRE(gpu.scheduler().steps() == 1000);
  std::printf("%s, 1000 steps to t = %.4g s (CPU %.4g s):\n", what, gpu.scheduler().time(),
              cpu.scheduler().time());
  CHECK(difference(gpu, cpu, {"p", "v", "R"}) <= 1e-12);
  check_within_round_off(gpu, cpu, cpu_ulp, {"p", "v", "R", "x", "rho", "Rdot"});
}

}  // namespace

TEST_CASE("gpu sph: the seed scene's first 1000 steps with fixed bubble steps match the CPU",
          "[gpu][sph]") {
  require_device();
  // rk4 with a fixed step: no step decision can tip, so the difference is round-off (the
  // device's transcendental functions) carried over 1000 steps. R' is the most sensitive
  // field: on the CPU an ulp of the initial pressure moves it by 1.8e-11 of its largest value
  // over these 1000 steps (docs/performance.md).
  check_first_1000_steps("rk4", {"integrator.integrator=\"rk4\"", "integrator.fixed_step=2e-10"});
}

TEST_CASE("gpu sph: Verlet steps, 1000 of them with fixed bubble steps, match the CPU",
          "[gpu][sph]") {
  require_device();
  // Two sweeps a step, each after a barrier of its own: the check that no phase reads a rate
  // the other sweep is writing.
  check_first_1000_steps("Verlet, rk4",
                         {"integrator.integrator=\"rk4\"", "integrator.fixed_step=2e-10",
                          "sph.time_integrator=\"verlet\"", "sph.cfl=1"});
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

TEST_CASE("gpu sph: stages 1 -> 2 -> 3 at L/200 to 0.7 ms on the device as on the CPU",
          "[gpu][sph]") {
  require_device();
  // Runs that keep their energy (energy_gain 5e-5 and 6e-6 of the scale): 21 particles turn to
  // foam and 4 fly off alone. (tests/test_resident_layer.cpp's L/100 run with ring_phase 0
  // goes through 3 -> 2 as well, but there the predictor-corrector gains 0.23 of the energy's
  // scale: one ulp of the initial pressure moves its final p by 1.5 times its largest value on
  // the CPU itself, so it can only be compared to the bit, as that test does on the host.)
  //
  // The yardstick is the envelope of the CPU's runs 1 to 4 ulps up and down. The runs end in
  // a few distinct outcomes, not in a continuum, and one or two runs may miss the one the GPU
  // takes. Measured on the development machine (2026-12-24, 66f961a, the first scene), the
  // final energy, momentum and p against the unperturbed run's, k ulps away:
  //     k      +1       -1      +2      -2      +3      -3      +4      -4
  //     E   1.05e-7   7.6e-6  3.08e-6 1.04e-7 3.44e-6 3.44e-6 1.53e-6 8.03e-6
  //     mom 1.43e-13 1.05e-13 7.0e-13 1.2e-13 4.8e-14 1.1e-15 1.64e-12 4.95e-13
  //     p   0.040    0.607    0.432   0.040   0.423   0.423   0.248   0.589
  // and 66f961a's GPU (NVIDIA H200) took the +4 outcome to the digits shown (30027 steps, as
  // +4's; E 1.53e-6, mom 1.6e-12, p 0.248): 11 times the one-ulp runs' momentum spread, which
  // failed this test when its yardstick was those two alone.
  for (const auto& keys : std::vector<std::vector<std::string>>{
           {"dt_out=1e-6"},
           {"dt_out=1e-6", "bubble.ring_phase=0", "sph.time_integrator=\"verlet\""}}) {
    ParticleSimulation cpu(seed(2.5e-4, 7e-4, keys)), gpu(seed(2.5e-4, 7e-4, keys));
    gpu.use_device_layer(false);
    test::SumsRecorder cpu_sums(cpu), gpu_sums(gpu);
    std::vector<std::unique_ptr<ParticleSimulation>> ulps;
    std::vector<ParticleSimulation*> ulp_runs;
    std::vector<std::unique_ptr<test::SumsRecorder>> ulp_sums;
    for (int k : {1, -1, 2, -2, 3, -3, 4, -4}) {
      auto away = keys;
      away.push_back(ulps_away(k));
      ulps.push_back(std::make_unique<ParticleSimulation>(seed(2.5e-4, 7e-4, away)));
      ulp_sums.push_back(std::make_unique<test::SumsRecorder>(*ulps.back()));
      ulp_runs.push_back(ulps.back().get());
    }
    // The CPU's nine runs on threads of their own while the device runs (each takes the bits
    // it takes alone: tests/test_coupled.cpp), so that the yardstick costs the device's
    // machine about one run's time, not nine.
    std::vector<std::function<void()>> cpu_runs{[&] { cpu.run_quiet(-1, &cpu_sums); }};
    for (std::size_t k = 0; k < ulps.size(); ++k)
      cpu_runs.push_back([&, k] { ulps[k]->run_quiet(-1, ulp_sums[k].get()); });
    test::run_on_threads(cpu_runs, [&] { gpu.run_quiet(-1, &gpu_sums); });
    INFO(keys.back());
    CHECK(gpu.scheduler().time() == cpu.scheduler().time());
    const auto& rows_cpu = cpu.events()->rows;
    const auto& rows_gpu = gpu.events()->rows;
    std::printf("L/200 to 0.7 ms, %s: %ld steps (CPU %ld), %zu stage changes (CPU %zu)\n",
                keys.back().c_str(), gpu.scheduler().steps(), cpu.scheduler().steps(),
                rows_gpu.size(), rows_cpu.size());
    // The same particles change stage in the same order (the rows' particle and stages).
    REQUIRE(rows_gpu.size() == rows_cpu.size());
    auto key = [](const std::string& row) {
      const auto a = row.find(','), b = row.find(',', row.find(',', row.find(',', a + 1) + 1) + 1);
      return row.substr(a, b - a);
    };
    bool lone = false;
    for (std::size_t k = 0; k < rows_cpu.size(); ++k) {
      CHECK(key(rows_gpu[k]) == key(rows_cpu[k]));
      lone = lone || key(rows_cpu[k]).find(",2,3") != std::string::npos;
    }
    CHECK(lone);
    check_within_round_off(gpu, cpu, ulp_runs, {"p", "v", "R", "K"});
    // The momentum and energy series, taken from the fields the device hands back at each
    // output time, against the CPU's own spread likewise.
    REQUIRE(gpu_sums.rows.size() == cpu_sums.rows.size());
    const std::size_t last = cpu_sums.rows.size() - 1;
    const double E = cpu_sums.energy(last), mom = cpu_sums.value(last, "momentum");
    const double dE = std::abs(gpu_sums.energy(last) - E),
                 dmom = std::abs(gpu_sums.value(last, "momentum") - mom);
    double spread_E = 0.0, spread_mom = 0.0;
    for (const auto& u : ulp_sums) {
      REQUIRE(u->rows.size() == cpu_sums.rows.size());
      spread_E = std::max(spread_E, std::abs(u->energy(last) - E));
      spread_mom = std::max(spread_mom, std::abs(u->value(last, "momentum") - mom));
    }
    std::printf("  energy %.3g (CPU's spread %.3g), momentum %.3g (%.3g), relative\n",
                dE / std::abs(E), spread_E / std::abs(E), dmom / std::abs(mom),
                spread_mom / std::abs(mom));
    CHECK(dE <= 10.0 * spread_E + 1e-14 * std::abs(E));
    CHECK(dmom <= 10.0 * spread_mom + 1e-14 * std::abs(mom));
  }
}

TEST_CASE("gpu sph: one block, a cluster and a grid take the same steps to the bit",
          "[gpu][sph][layout]") {
  require_device();
  // The executors differ only in their barriers and in how they reduce; every reduction is a
  // maximum (exact in any order), every order-dependent sum is taken by one thread, and the
  // stage changes are put in the CPU's order on the host. So the three layouts must agree
  // bit for bit, through the stages: L/200 to 0.7 ms with the default dopri5, 21 particles
  // to foam and 4 alone (the stage test above), and the seed's first 1000 steps. The kernels
  // are the ones built without fused multiply-adds: with them, nvcc fuses the same source
  // differently in each layout's kernel where their code around it differs (47d3886's
  // kernels, NVIDIA H200: block and cluster 1e-13 apart after the seed's first 1000 steps),
  // which says nothing of the executors.
  const auto counter = [](const ParticleSimulation& sim, const char* name) {
    for (const auto& [key, value] : sim.counters())
      if (key == name) return value;
    return 0.0;
  };
  for (const auto& [spacing, t_end, steps] :
       {std::tuple{2.5e-4, 7e-4, -1L}, std::tuple{5e-5, 1e-2, 1000L}}) {
    std::vector<std::unique_ptr<ParticleSimulation>> runs;
    for (const char* layout : {"block", "cluster", "grid"}) {
      runs.push_back(std::make_unique<ParticleSimulation>(
          seed(spacing, t_end, {"dt_out=1e-6", fmt::format("cuda_layout=\"{}\"", layout)})));
      ParticleSimulation& sim = *runs.back();
      sim.use_device_layer(false);
      sim.run_quiet(steps);
      std::printf("L = %.3g m / %zu particles, %s: %ld steps, %g blocks of %g threads\n", 0.05,
                  sim.store().size(), layout, sim.scheduler().steps(), counter(sim, "gpu_blocks"),
                  counter(sim, "gpu_threads_per_block"));
    }
    ParticleSimulation &block = *runs[0], &cluster = *runs[1], &grid = *runs[2];
    CHECK(counter(block, "gpu_blocks") == 1.0);
    CHECK(counter(cluster, "gpu_blocks") >= 2.0);
    CHECK(counter(grid, "gpu_blocks") >= 1.0);
    for (ParticleSimulation* sim : {&block, &cluster, &grid}) {
      // One launch at least per output interval reached (dt_out = 1 us), each timed.
      CHECK(counter(*sim, "gpu_launches") >= std::floor(sim->scheduler().time() / 1e-6));
      CHECK(counter(*sim, "gpu_kernel_seconds") > 0.0);
    }
    for (ParticleSimulation* other : {&cluster, &grid}) {
      CHECK(other->scheduler().steps() == block.scheduler().steps());
      CHECK(other->scheduler().time() == block.scheduler().time());
      CHECK(difference(*other, block, {"p", "v", "R", "Rdot", "K", "x", "rho", "stage"}) == 0.0);
      CHECK(other->events()->rows == block.events()->rows);
      for (const char* c : {"bubble_steps", "bubble_rejected", "bubble_rhs_evals"})
        CHECK(counter(*other, c) == counter(block, c));
    }
  }
}

TEST_CASE("gpu sph: backend = cuda runs the resident layer", "[gpu][sph]") {
  require_device();
  ParticleSimulation sim(seed(5e-4, 2e-5, {"backend=\"cuda\""}));
  REQUIRE(sim.resident_layer() != nullptr);
  sim.run_quiet();
  CHECK(sim.scheduler().time() == 2e-5);
  CHECK(sim.resident_layer()->run_seconds() > 0.0);
}

TEST_CASE("gpu sph: the phase timing gives each phase's warps in the cluster", "[gpu][sph]") {
  require_device();
  // The diagnostic of gpu/README.md ("Which warp a phase waits for"), read at the layer's
  // first launch: the seed's 1000 particles, a cluster of 9 blocks of 128 threads (32 warps
  // for the particles and the lead's, gpu/layer_resident.cu find_shape).
  setenv("BUBBLY_GPU_PHASE_TIMES", "1", 1);
  ParticleSimulation sim(seed(5e-5, 2e-7, {"backend=\"cuda\""}));
  sim.run_quiet();
  unsetenv("BUBBLY_GPU_PHASE_TIMES");
  Sums sums;
  sim.resident_layer()->counters(sums);
  const auto value = [&](const std::string& name) {
    for (const auto& [n, v] : sums)
      if (n == name) return v;
    return -1.0;
  };
  const double warps = value("gpu_blocks") * value("gpu_threads_per_block") / 32.0;
  REQUIRE(warps == 36.0);
  for (int k = 0; k < 4; ++k) {  // the four barriers of every predictor-corrector step
    const std::string p = fmt::format("gpu_barrier_{:02}_", k);
    const double phase = value(p + "cycles_per_step"),
                 mean = value(p + "warp_mean_cycles_per_step"),
                 slowest = value(p + "slowest_warp_cycles_per_step");
    std::printf("  %02d phase %.0f, warps' mean %.0f, slowest %.0f (warp %.0f)\n", k, phase, mean,
                slowest, value(p + "slowest_warp"));
    CHECK(mean > 0.0);
    CHECK(slowest >= mean);
    // A warp's work ends at its arrival, within the phase the lead measures from barrier to
    // barrier (on other SMs' clocks, whose rates are the same).
    CHECK(slowest <= 1.05 * phase);
    CHECK(value(p + "slowest_warp") >= 0.0);
    CHECK(value(p + "slowest_warp") < warps);
    // Each warp's own: the slowest is the largest of them, the mean their mean.
    double most = -1.0, sum = 0.0;
    for (int w = 0; w < static_cast<int>(warps); ++w) {
      const double own = value(fmt::format("{}warp_{:02}_cycles_per_step", p, w));
      CHECK(own >= 0.0);
      most = std::max(most, own);
      sum += own;
    }
    CHECK(most == slowest);
    CHECK(std::abs(sum / warps - mean) <= 1e-9 * mean);
  }
}

TEST_CASE("gpu sph: an ensemble of layers in one launch, each as on the CPU alone",
          "[gpu][sph][ensemble]") {
  require_device();
  // Member k starts at 100 + 10 k atmospheres; `pressure_key` is its sph.p_initial line.
  const auto member = [](const std::string& pressure_key) {
    return seed(5e-4, 5e-5,
                {pressure_key, "integrator.integrator=\"rk4\"", "integrator.fixed_step=2e-9"});
  };
  const auto p_initial = [](std::size_t k) {
    return 101325.0 * (100 + 10 * static_cast<double>(k));
  };
  std::vector<Scene> scenes;
  for (std::size_t k = 0; k < 8; ++k)
    scenes.push_back(member(fmt::format("sph.p_initial={:.17g}", p_initial(k))));
  LayerEnsemble ensemble(scenes, ResidentLayer::Where::device, false);
  ensemble.run();
  for (std::size_t k = 0; k < scenes.size(); ++k) {
    ParticleSimulation alone(scenes[k]), alone_gpu(scenes[k]),
        alone_ulp(member(one_ulp_up(p_initial(k))));
    alone_gpu.use_device_layer(false);
    alone.run_quiet();
    alone_gpu.run_quiet();
    alone_ulp.run_quiet();
    INFO("member " << k);
    CHECK_FALSE(ensemble.failed(k));
    CHECK(ensemble.time(k) == alone.scheduler().time());
    // The member's block runs the kernel of a scene alone on the device: the same bits.
    std::printf("member %zu against the same scene alone on the device:\n", k);
    CHECK(difference(ensemble.member(k), alone_gpu, {"p", "v", "R", "K", "x", "rho"}) == 0.0);
    check_within_round_off(ensemble.member(k), alone, alone_ulp, {"p", "v", "R"});
  }
}
