// `bubbly bench layer`: the whole coupled step resident on the GPU (framework/resident_layer.hpp,
// gpu/layer_resident.hpp).
//
//   layer_gpu/N=...       the seed layer (three-stage scheme, dopri5 at rtol 1e-6, L/1000
//                         spacing) stretched to N particles, stepped on the device from its
//                         release: particle-steps per second, and beside it the memory floor:
//                         the bytes of each particle's state read once and written once per
//                         step (layer_state_bytes) over the measured device-to-device copy
//                         bandwidth.
//   layer_gpu/N=.../layout=...  the same in one layout (cuda_layout: block, cluster, grid),
//                         side by side for the small layers.
//   layer_copy_bandwidth  that bandwidth: cudaMemcpy device to device of 1 GiB (read + write).
//   layer_ensemble_gpu    1000 independent small layers (L/100, p_initial 100 ... 200 atm, K0
//                         0.5e-4 ... 2e-4) in one launch, one thread block each.
#include <benchmark/benchmark.h>
#include <fmt/format.h>

#include <cstdio>
#include <exception>
#include <string>
#include <vector>

#include "bench/layer.hpp"
#include "framework/particle_simulation.hpp"
#include "framework/registry.hpp"
#include "framework/resident_layer.hpp"
#include "gpu/device.hpp"
#include "gpu/layer_resident.hpp"

namespace bubbly {

namespace {

/// The layouts a benchmark's second argument names (the scene's cuda_layout).
constexpr const char* layouts[] = {"auto", "block", "cluster", "grid"};

/// The seed layer with bubbles at the seed spacing, n particles, on the device.
std::string seed_layer_scene(long n, double spacing, double p_initial, double K0,
                             const char* layout = "auto") {
  return fmt::format(R"(
kind = "sph"
t_end = 1.0
dt_out = 1.0
backend = "cuda"
cuda_layout = "{}"
[sph]
length = {:.17g}
spacing = {:.17g}
p_initial = {:.17g}
[eos]
closure = "three_stage"
[bubble]
K0 = {:.17g}
[integrator]
integrator = "dopri5"
rtol = 1e-6
)",
                     layout, static_cast<double>(n) * spacing, spacing, p_initial, K0);
}

double copy_bandwidth() {
  static const double b = gpu::device_copy_bandwidth(std::size_t{1} << 30);
  return b;
}

void layer_gpu(benchmark::State& state) {
  const long n = state.range(0);
  const Registry registry = builtin_registry();
  try {
    const Scene scene =
        Scene::parse(seed_layer_scene(n, 5e-5, 1.519875e7, 1e-4, layouts[state.range(1)]), "bench",
                     {}, registry.modules());
    ParticleSimulation sim(scene);
    // Steps per iteration: the device returns to the host once per call (run_quiet), so a
    // call holds enough steps to be timed against its launch.
    const long steps = n >= 1000000 ? 2 : n >= 100000 ? 10 : 200;
    sim.run_quiet(steps);  // the release's first steps, the context and the buffers
    long done = 0;
    double device = 0.0;
    for (auto _ : state) {
      const double before = sim.resident_layer()->run_seconds();
      sim.run_quiet(steps);
      device += sim.resident_layer()->run_seconds() - before;
      done += steps;
    }
    const double particle_steps = static_cast<double>(done) * static_cast<double>(n);
    const double bandwidth = copy_bandwidth();
    state.counters["particles"] = static_cast<double>(n);
    for (const auto& [name, value] : sim.counters())
      if (name == "gpu_blocks" || name == "gpu_threads_per_block") state.counters[name] = value;
    state.counters["particle_steps_per_s"] =
        benchmark::Counter(particle_steps, benchmark::Counter::kIsRate);
    state.counters["kernel_particle_steps_per_s"] = device > 0.0 ? particle_steps / device : 0.0;
    state.counters["state_bytes_per_particle_step"] = layer_state_bytes();
    state.counters["copy_bandwidth_B_per_s"] = bandwidth;
    // The floor: every state byte read once and written once per step at the copy bandwidth.
    const double floor = bandwidth / layer_state_bytes();
    state.counters["floor_particle_steps_per_s"] = floor;
    state.counters["fraction_of_floor"] = device > 0.0 ? particle_steps / device / floor : 0.0;
  } catch (const std::exception& e) {
    state.SkipWithError(e.what());
  }
}

void layer_copy_bandwidth(benchmark::State& state) {
  try {
    for (auto _ : state) state.counters["copy_bandwidth_B_per_s"] = copy_bandwidth();
    for (const LayerStateField& f : layer_state_fields())
      state.counters[std::string("bytes_") + f.name] = f.bytes;
  } catch (const std::exception& e) {
    state.SkipWithError(e.what());
  }
}

void layer_ensemble_gpu(benchmark::State& state) {
  const long scenes = state.range(0);
  const long steps = state.range(1);
  const Registry registry = builtin_registry();
  try {
    std::vector<Scene> members;
    for (long k = 0; k < scenes; ++k) {
      const double f = scenes > 1 ? static_cast<double>(k) / static_cast<double>(scenes - 1) : 0.5;
      members.push_back(Scene::parse(
          seed_layer_scene(100, 5e-4, 101325.0 * (100.0 + 100.0 * f), 0.5e-4 + 1.5e-4 * f),
          fmt::format("member{}", k), {}, registry.modules()));
    }
    // One step first, untimed: the kernel's first launch also loads its module (CUDA's lazy
    // loading, tens of milliseconds that differ by build), which the timed runs should not hold.
    LayerEnsemble(members).run(1);
    double device = 0.0;
    long particles = 0;
    for (auto _ : state) {
      state.PauseTiming();
      LayerEnsemble ensemble(members);  // allocation and the first upload: not timed
      state.ResumeTiming();
      ensemble.run(steps);
      device += ensemble.run_seconds();
      particles = 0;
      for (std::size_t k = 0; k < ensemble.size(); ++k)
        particles += static_cast<long>(ensemble.member(k).store().size());
    }
    const double particle_steps = static_cast<double>(state.iterations()) *
                                  static_cast<double>(steps) * static_cast<double>(particles);
    state.counters["scenes"] = static_cast<double>(scenes);
    state.counters["particle_steps_per_s"] =
        benchmark::Counter(particle_steps, benchmark::Counter::kIsRate);
    state.counters["scene_steps_per_s"] = benchmark::Counter(
        static_cast<double>(state.iterations() * steps * scenes), benchmark::Counter::kIsRate);
    state.counters["kernel_particle_steps_per_s"] = device > 0.0 ? particle_steps / device : 0.0;
  } catch (const std::exception& e) {
    state.SkipWithError(e.what());
  }
}

}  // namespace

int register_layer_benchmarks() {
  if (gpu::device_count() == 0) {
    std::fprintf(stderr, "bench layer: no CUDA device, the GPU layer benchmarks are left out\n");
    return 0;
  }
  benchmark::RegisterBenchmark("layer_copy_bandwidth", layer_copy_bandwidth)->Iterations(1);
  for (long n : {1000L, 10000L, 100000L, 1000000L, 10000000L})
    benchmark::RegisterBenchmark(fmt::format("layer_gpu/N={}", n).c_str(), layer_gpu)
        ->Args({n, 0})
        ->Unit(benchmark::kMillisecond)
        ->UseRealTime();
  // The small layers in each layout, side by side (auto above picks cluster at 1e3, grid at
  // 1e4: more than a cluster holds).
  for (long n : {1000L, 10000L})
    for (long layout = 1; layout < 4; ++layout)
      if (!(n > 8192 && layout == 2))
        benchmark::RegisterBenchmark(
            fmt::format("layer_gpu/N={}/layout={}", n, layouts[layout]).c_str(), layer_gpu)
            ->Args({n, layout})
            ->Unit(benchmark::kMillisecond)
            ->UseRealTime();
  benchmark::RegisterBenchmark("layer_ensemble_gpu/scenes=1000/steps=1000", layer_ensemble_gpu)
      ->Args({1000, 1000})
      ->Unit(benchmark::kMillisecond)
      ->UseRealTime();
  return 12;
}

}  // namespace bubbly
