// The resident layer's phases (gpu/layer_phases.hpp), the algorithm the GPU kernel runs, taken
// on the host by a plain loop per phase (ParticleSimulation::emulate_resident_layer) against
// the CPU operators (SphHydro, ThreeStageClosure, GasPhaseOperator) on the same scene: an
// independent composition of the same laws (the operators' loops, cell list, insertion sort
// and batch against the phases' transposition sorts, candidate ranges and serial sums). Both
// evaluate the same expressions in the same order, so they must agree to the last bit; any
// difference is a phase taken out of order or a term left out. What remains untested here is
// the CUDA mechanics (barriers, memory), which tests/test_gpu_sph.cpp checks on a device.
#include <algorithm>
#include <catch2/catch.hpp>
#include <cstdio>
#include <memory>
#include <string>
#include <vector>

#include "framework/errors.hpp"
#include "framework/log.hpp"
#include "gpu/layer_phases.hpp"
#include "support.hpp"

using namespace bubbly;

namespace {

// K_interp too: both interpolate it from the end state, after every closure.
const std::vector<std::string> compared{
    "x", "v", "rho", "p", "R", "Rdot", "K", "K_interp", "stage", "Kdot", "h_bubble", "p_gas", "c"};

struct Pair {
  ParticleSimulation cpu, emulated;
  explicit Pair(const Scene& scene) : cpu(scene), emulated(scene) {
    emulated.emulate_resident_layer();
  }
  void run(long max_steps = -1) {
    cpu.run_quiet(max_steps);
    emulated.run_quiet(max_steps);
  }
  double difference() {
    return test::relative_difference(test::concatenated_fields(emulated.store(), compared),
                                     test::concatenated_fields(cpu.store(), compared),
                                     compared.size());
  }
  static const std::vector<std::string>& stage_rows(const ParticleSimulation& s) {
    static const std::vector<std::string> none;
    const EventTable* t = s.events();
    return t ? t->rows : none;
  }
};

Scene seed(double spacing, double t_end, const std::vector<std::string>& more = {}) {
  return test::scene_from(test::seed_layer(spacing, t_end, "three_stage"), more);
}

void check_same(Pair& p, const char* what) {
  const double d = p.difference();
  const auto& rows_cpu = Pair::stage_rows(p.cpu);
  const auto& rows_emu = Pair::stage_rows(p.emulated);
  std::printf("%s: %ld steps (CPU %ld), %zu stage changes; largest relative difference %.3g\n",
              what, p.emulated.scheduler().steps(), p.cpu.scheduler().steps(), rows_cpu.size(), d);
  CHECK(p.emulated.scheduler().steps() == p.cpu.scheduler().steps());
  CHECK(p.emulated.scheduler().time() == p.cpu.scheduler().time());
  CHECK(d == 0.0);
  CHECK(rows_emu == rows_cpu);
  // The global sums (the boundary impulses and work among them) and the bubble counters.
  for (const auto& [a, b] : {std::pair{p.cpu.sums(), p.emulated.sums()},
                             std::pair{p.cpu.counters(), p.emulated.counters()}}) {
    REQUIRE(a.size() == b.size());
    for (std::size_t k = 0; k < a.size(); ++k) {
      INFO(a[k].first);
      CHECK(b[k].second == a[k].second);
    }
  }
}

/// The seed scene's first `steps` steps in the host emulation, with no output time among them
/// (no synchronisation), and what read(simulation) takes from the run.
template <class Read>
auto emulated_seed_steps(const std::vector<std::string>& more, long steps, Read&& read) {
  std::vector<std::string> keys{"dt_out=1e-3"};
  keys.insert(keys.end(), more.begin(), more.end());
  ParticleSimulation s(seed(5e-5, 1e-3, keys));
  s.emulate_resident_layer();
  s.run_quiet(steps);
  REQUIRE(s.scheduler().steps() == steps);
  REQUIRE(s.resident_layer() != nullptr);
  return read(s);
}

}  // namespace

TEST_CASE("resident layer: the seed scene's first 1000 steps, the same bits as the operators",
          "[resident]") {
  Pair p(seed(5e-5, 1e-2));
  p.run(1000);
  check_same(p, "seed L/1000, 1000 steps");
  CHECK(p.cpu.scheduler().steps() == 1000);
}

TEST_CASE("resident layer: stages 1 -> 2 -> 3 -> 2 -> 3 at L/100 to 0.7 ms, the same bits",
          "[resident]") {
  // At L/100 the outermost particle flies off alone at 0.21 ms and is caught again at
  // 0.26 ms; the one at the wall loses its last neighbour at 0.69 ms. That is the run with
  // the steps the hydrodynamics alone bounds: at this spacing the bubbles' bound of the step
  // (bubble.ring_phase, tested below) binds and the stage changes come elsewhere. Without the
  // bound the predictor-corrector gains 0.23 of the energy's scale here, and the lone stage
  // comes from that gain: runs that keep their energy (cfl 0.1, or Verlet) have no stage 3 at
  // L/100. The run is kept because it takes every stage change the phases record, 3 -> 2
  // included, and a comparison to the bit does not care whether the physics is converged.
  Pair p(seed(5e-4, 7e-4, {"dt_out=1e-6", "bubble.ring_phase=0"}));
  // Watched, so that the fields are synchronised at every output time as for the output
  // files, and the sums are recorded there.
  test::SumsRecorder cpu_sums(p.cpu), emulated_sums(p.emulated);
  p.cpu.run_quiet(-1, &cpu_sums);
  p.emulated.run_quiet(-1, &emulated_sums);
  check_same(p, "seed L/100 to 0.7 ms");
  REQUIRE(emulated_sums.rows.size() == cpu_sums.rows.size());
  CHECK(emulated_sums.rows == cpu_sums.rows);
  CHECK(emulated_sums.times == cpu_sums.times);
  // The scene goes through every stage change the phases record.
  const auto& rows = Pair::stage_rows(p.cpu);
  bool foam = false, lone = false, back = false;
  for (const auto& r : rows) {
    foam = foam || r.find(",1,2,") != std::string::npos;
    lone = lone || r.find(",2,3,") != std::string::npos;
    back = back || r.find(",3,2,") != std::string::npos;
  }
  CHECK(foam);
  CHECK(lone);
  CHECK(back);
}

TEST_CASE("resident layer: the bubbles' bound of the step, where it binds, the same bits",
          "[resident]") {
  // At L/100 the step of the hydrodynamics is long against the bubbles' ringing: the bound
  // dt <= ring_phase / rate (GasPhaseOperator::stable_step) sets it, so the run takes more
  // steps than without the bound, and the phases must take exactly the operators' steps.
  Pair bound(seed(5e-4, 2e-4));
  bound.cpu.run_quiet(-1);
  bound.emulated.run_quiet(-1);
  check_same(bound, "seed L/100 to 0.2 ms, ring_phase 1");
  Pair free(seed(5e-4, 2e-4, {"bubble.ring_phase=0"}));
  free.cpu.run_quiet(-1);
  CHECK(bound.cpu.scheduler().steps() > free.cpu.scheduler().steps());
}

TEST_CASE("resident layer: a bubble that fails stops both at the same state", "[resident]") {
  // A budget of a few step attempts per bubble substep (integrator.max_steps) at a tight
  // tolerance makes the bubble at the free end fail after some tens of steps, in the first or
  // the second half-step depending on the budget. The phases take the first half-step in the
  // predictor's phase (before layer_predict) and must then undo the predictor: the clock, the
  // failure and the fields must be the CPU's, which stops before its hydrodynamics. The
  // bubbles' own fields are not compared: the CPU's batch keeps none of a failed call's new
  // states, the phases keep each bubble's (a failed run writes no snapshot of either).
  const std::vector<std::string> kept{"x", "v", "rho", "p", "K", "stage", "Kdot", "p_gas", "c"};
  int first_half = 0, second_half = 0;
  for (const int attempts : {1, 2, 3, 5, 8}) {
    Pair p(seed(5e-4, 2e-4,
                {"integrator.max_steps=" + std::to_string(attempts), "integrator.rtol=1e-10"}));
    Failure cpu, emulated;
    try {
      p.cpu.run_quiet(-1);
    } catch (const RunFailure& e) {
      cpu = e.failure();
    }
    try {
      p.emulated.run_quiet(-1);
    } catch (const RunFailure& e) {
      emulated = e.failure();
    }
    INFO("max_steps " << attempts);
    REQUIRE(cpu.particle >= 0);
    CHECK(emulated.particle == cpu.particle);
    CHECK(emulated.time == cpu.time);
    CHECK(emulated.reason == cpu.reason);
    CHECK(p.emulated.scheduler().steps() == p.cpu.scheduler().steps());
    CHECK(p.emulated.scheduler().time() == p.cpu.scheduler().time());
    const double d =
        test::relative_difference(test::concatenated_fields(p.emulated.store(), kept),
                                  test::concatenated_fields(p.cpu.store(), kept), kept.size());
    CHECK(d == 0.0);
    // Which half-step failed: in the first, the CPU stopped before its hydrodynamics, so its
    // positions are those of the same run stopped before the failing step.
    const long steps = p.cpu.scheduler().steps();
    ParticleSimulation before(p.cpu.scene());
    before.run_quiet(steps);
    const bool first = test::concatenated_fields(before.store(), {"x"}) ==
                       test::concatenated_fields(p.cpu.store(), {"x"});
    (first ? first_half : second_half)++;
    std::printf("max_steps %d: particle %ld failed at %.9g s in the %s half of step %ld\n",
                attempts, cpu.particle, cpu.time, first ? "first" : "second", steps + 1);
  }
  // Both ways of failing were taken.
  CHECK(first_half > 0);
  CHECK(second_half > 0);
}

TEST_CASE("resident layer: a broken cell order is sorted and swept again, to the same bits",
          "[resident]") {
  // The sweep takes the last step's order by (cell, index) and checks it on the way
  // (gpu::LayerSweep, in the corrector's phase of gpu::layer_run_to); the seed's particles keep
  // that order, so the check never fails there. Two entries of the emulation's order swapped
  // stand in for two particles that changed places: the next step's sweep must find the order
  // broken, undo that phase's second bubble step (1 barrier), sort the order (one
  // transposition pass and one that finds nothing: 4), place the particles (1) and take the
  // phase again (1). The CPU builds its cell list every step: it is the reference, counters
  // included.
  Pair p(seed(5e-5, 1e-2));
  p.run(500);
  p.emulated.resident_layer()->emulate_broken_cell_order(200);
  p.run(1000);
  check_same(p, "seed L/1000, the cell order broken at step 500");
  ParticleSimulation plain(seed(5e-5, 1e-2));  // the same two calls, the order left alone
  plain.emulate_resident_layer();
  plain.run_quiet(500);
  plain.run_quiet(1000);
  CHECK(p.emulated.resident_layer()->emulated_barriers() ==
        plain.resident_layer()->emulated_barriers() + 7);
}

TEST_CASE("resident layer: a broken order by x is sorted and the foam's rates taken again",
          "[resident]") {
  // The closure's pass finishes the stage-2 particles in place, their cell rates from their
  // neighbours in the last order by x, and checks that order on the way (gpu::layer_finish_gas);
  // the seed's particles keep it, so the check never fails there. A stage-2 particle swapped
  // with its successor in the emulation's order stands in for two particles that changed
  // places: the next pass takes that particle's rate from the wrong neighbours, finds the
  // order broken, sorts it (one transposition pass and one that finds nothing: 4 barriers),
  // places the particles (1) and takes the rates again (1). The CPU sorts its order every
  // step with foam: it is the reference, to the bit.
  Pair p(seed(5e-4, 7e-4, {"dt_out=1e-6", "bubble.ring_phase=0"}));
  p.run(2500);
  REQUIRE(p.emulated.resident_layer() != nullptr);
  p.emulated.resident_layer()->emulate_broken_position_order();
  // Compared right after the step that found it: the rate of K is filtered over the steps
  // that follow, which forget a wrong rate within a few hundred.
  p.run(2501);
  CHECK(p.difference() == 0.0);
  p.run(4000);
  check_same(p, "L/100, 4000 steps, the order by x broken at step 2500");
  ParticleSimulation plain(seed(5e-4, 7e-4, {"dt_out=1e-6", "bubble.ring_phase=0"}));
  plain.emulate_resident_layer();
  plain.run_quiet(2500);  // the same calls, the order left alone
  plain.run_quiet(2501);
  plain.run_quiet(4000);
  CHECK(p.emulated.resident_layer()->emulated_barriers() ==
        plain.resident_layer()->emulated_barriers() + 6);
}

TEST_CASE("resident layer: rk4, hyperbolic law, p_void = zero, Lie splitting, gauge pressure",
          "[resident]") {
  Pair p(
      seed(5e-4, 3e-4,
           {"integrator.integrator=\"rk4\"", "integrator.fixed_step=5e-9",
            "bubble.stage3_law=\"hyperbolic\"", "eos.p_void=\"zero\"", "sph.splitting=\"lie\""}));
  p.run();
  check_same(p, "rk4, hyperbolic, p_void zero, Lie");
  Pair g(seed(5e-4, 3e-4,
              {"sph.surface_pressure=\"gauge\"", "bubble.stage3_rate=\"continuity\"",
               "integrator.integrator=\"rosenbrock\""}));
  g.run();
  check_same(g, "gauge pressure, continuity rate, rosenbrock");
}

TEST_CASE("resident layer: Verlet steps, the same bits as the operators", "[resident]") {
  // Two sweeps a step (momentum at the midpoint, continuity at the end), each with its own
  // cell list: each must leave the rates it does not write as the other left them.
  Pair p(seed(5e-5, 1e-2, {"sph.time_integrator=\"verlet\"", "sph.cfl=1"}));
  p.run(1000);
  check_same(p, "seed L/1000, Verlet cfl 1, 1000 steps");
  CHECK(p.cpu.scheduler().steps() == 1000);
  // Through the stages, with the foam's cell rates and the outer surface's lone particle.
  Pair stages(
      seed(5e-4, 7e-4, {"dt_out=1e-6", "bubble.ring_phase=0", "sph.time_integrator=\"verlet\""}));
  test::SumsRecorder cpu_sums(stages.cpu), emulated_sums(stages.emulated);
  stages.cpu.run_quiet(-1, &cpu_sums);
  stages.emulated.run_quiet(-1, &emulated_sums);
  check_same(stages, "seed L/100 to 0.7 ms, Verlet");
  CHECK(emulated_sums.rows == cpu_sums.rows);
  CHECK(Pair::stage_rows(stages.cpu).size() > 2);
}

TEST_CASE("resident layer: a step takes 3 barriers, a Verlet step 9", "[resident]") {
  // Each barrier is a synchronisation of every thread on the device, a step's fixed cost for a
  // small scene (gpu/README.md). The seed's early steps have no foam and keep the cell order
  // (the particles do not cross), and no output time falls among them, so steps 501 to 1000
  // take the plain count each: the difference between runs of 1000 and 500 steps, in which
  // the first step's extra phases, the flush and the end's synchronisation cancel.
  const auto barriers = [](const std::vector<std::string>& more, long steps) {
    return emulated_seed_steps(more, steps, [](const ParticleSimulation& s) {
      return s.resident_layer()->emulated_barriers();
    });
  };
  CHECK(barriers({}, 1000) - barriers({}, 500) == 500 * 3);
  const std::vector<std::string> verlet{"sph.time_integrator=\"verlet\"", "sph.cfl=1"};
  CHECK(barriers(verlet, 1000) - barriers(verlet, 500) == 500 * 9);
}

TEST_CASE("resident layer: the bubbles' critical path is the slowest particle's count",
          "[resident]") {
  // A device phase lasts as long as its slowest thread: the emulation sums, over the phases
  // that step bubbles, the most right-hand sides any one particle took. With rk4 and a fixed
  // step longer than any half step, every stage-1 particle takes one rk4 step of 4 right-hand
  // sides per half step (solvers/rk4.hpp: 4 evaluations a step), so the path is 4 per phase,
  // two phases a Strang step, whatever the layer does; dopri5 takes at least 6 a step (7 at a
  // particle's first, then 6 with the last stage reused) and never fewer than the mean.
  const auto path = [](const std::vector<std::string>& more, long steps) {
    return emulated_seed_steps(more, steps, [](const ParticleSimulation& s) {
      double total = -1.0;
      for (const auto& [key, value] : s.counters())
        if (key == "bubble_rhs_evals") total = value;
      REQUIRE(total > 0.0);
      return std::pair{s.resident_layer()->emulated_critical_path(), total};
    });
  };
  const std::vector<std::string> rk4{"integrator.integrator=\"rk4\"", "integrator.fixed_step=1e-6"};
  const auto [rk4_500, rk4_500_total] = path(rk4, 500);
  const auto [rk4_1000, rk4_1000_total] = path(rk4, 1000);
  CHECK(rk4_1000.phases - rk4_500.phases == 2 * 500);
  CHECK(rk4_1000.rhs - rk4_500.rhs == 4 * 2 * 500);
  const auto [d_500, d_500_total] = path({}, 500);
  const auto [d_1000, d_1000_total] = path({}, 1000);
  const double phases = static_cast<double>(d_1000.phases - d_500.phases);
  const double critical = static_cast<double>(d_1000.rhs - d_500.rhs);
  CHECK(phases == 2 * 500);
  CHECK(critical >= 6.0 * phases);
  // The mean over the 1000 particles per phase cannot exceed the most.
  CHECK(critical >= (d_1000_total - d_500_total) / 1000.0);
}

TEST_CASE("resident layer: the foam's closures wait on a few Newton steps, not a bisection",
          "[resident]") {
  // The foam's closure is an iteration (foam_equilibrium) from the particle's last pressure,
  // which a step moves little: Newton's method converges quadratically from there, in 2 to 4
  // evaluations from starts 0.1% to 10% off the root (tests/test_stages.cpp). The emulation
  // sums, over the phases that close foam particles, the most evaluations one closure took:
  // the device's phases wait that long for the slowest. The seed layer at L/100 to 0.3 ms
  // has foam from the reflection on. A converged step taken for one outside the bracket and
  // bisected (the solver before 337e536) took a score of evaluations to come back.
  ParticleSimulation s(seed(5e-4, 3e-4, {"dt_out=1e-6", "bubble.ring_phase=0"}));
  s.emulate_resident_layer();
  s.run_quiet();
  const auto path = s.resident_layer()->emulated_critical_path();
  INFO("foam phases " << path.foam_phases << ", evaluations " << path.foam_evaluations);
  REQUIRE(path.foam_phases > 100);
  CHECK(path.foam_evaluations <= 8 * path.foam_phases);
}

TEST_CASE("resident layer: the sweep's candidates are the range a scan of the cells finds",
          "[resident]") {
  // gpu::detail::candidate_range, which walks the order by (cell, index) out from a particle's
  // own place, against the definition: the sorted positions whose particles' cells lie within
  // one of the particle's own cell (a contiguous range, the order being by cell). The layout
  // has the seed's spacing, a cell packed with 14 particles, cells left empty, and both ends.
  std::vector<double> x;
  const double dx = 1.0, width = 2.6;  // the seed's support in spacings
  for (int k = 0; k < 20; ++k) x.push_back(k * dx);
  for (int k = 0; k < 14; ++k) x.push_back(20.5 + 0.1 * k);  // 14 in one cell
  for (int k = 0; k < 6; ++k) x.push_back(30.0 + 4.0 * k);   // a cell or more apart
  for (int k = 0; k < 9; ++k) x.push_back(60.0 + 0.3 * k);
  const long n = static_cast<long>(x.size());
  // Stored out of index order, as a layer's particles are once they move.
  REQUIRE(n % 11 != 0);
  std::vector<double> xs(x.size());
  std::vector<int> by_cell(x.size());
  for (long q = 0; q < n; ++q) {
    const long i = (q * 11) % n;  // a permutation: 11 is prime and does not divide n
    xs[static_cast<std::size_t>(i)] = x[static_cast<std::size_t>(q)];
    by_cell[static_cast<std::size_t>(q)] = static_cast<int>(i);
  }
  const gpu::detail::CellFrame frame{0.0, 1.0 / width, x.back(),
                                     static_cast<long>(x.back() / width) + 1};
  gpu::LayerArrays A{};
  A.x = xs.data();
  A.by_cell = by_cell.data();
  const auto cell_of_particle = [&](int j) { return frame.cell(xs[static_cast<std::size_t>(j)]); };
  const auto cell = [&](long q) { return cell_of_particle(by_cell[static_cast<std::size_t>(q)]); };
  long widest = 0;
  for (long s = 0; s < n; ++s) {
    const int c = cell(s);
    long want_b = s, want_e = s + 1;
    for (long q = 0; q < n; ++q)
      if (cell(q) >= c - 1 && cell(q) <= c + 1) {
        want_b = std::min(want_b, q);
        want_e = std::max(want_e, q + 1);
      }
    long b = -1, e = -1;
    gpu::detail::candidate_range(A, n, s, c, cell_of_particle, b, e);
    CHECK(b == want_b);
    CHECK(e == want_e);
    widest = std::max(widest, e - b);
  }
  CHECK(widest > 14);  // the packed cell's ranges hold it whole
}

TEST_CASE("resident layer: the work order puts the bubbles first and the rest at a warp's start",
          "[resident]") {
  // gpu::layer_work_order against orders written out by hand (gpu/README.md, "The work
  // order"): the stage-1 particles in index order, then from the next multiple of 32 slots
  // the others in index order, -1 between; the identity where all are of one kind.
  const auto order = [](const std::vector<double>& stage) {
    std::vector<int> work(stage.size() + gpu::layer_work_padding, -2);
    const long used =
        gpu::layer_work_order(stage.data(), static_cast<long>(stage.size()), work.data());
    work.resize(static_cast<std::size_t>(used));
    return work;
  };
  CHECK(order({1, 1, 1}) == std::vector<int>{0, 1, 2});
  CHECK(order({2, 3, 2}) == std::vector<int>{0, 1, 2});
  // 36 stage-1 particles after three in foam and one alone: slots 0..35, then 28 empty, then
  // the four from slot 64.
  std::vector<double> stage(40, 1.0);
  stage[0] = stage[1] = stage[2] = 2.0;
  stage[3] = 3.0;
  std::vector<int> want;
  for (int i = 4; i < 40; ++i) want.push_back(i);
  want.resize(64, -1);
  for (int i : {0, 1, 2, 3}) want.push_back(i);
  CHECK(order(stage) == want);
  // 32 stage-1 particles fill a warp: the foam particle begins the next with no gap.
  std::vector<double> full(33, 1.0);
  full[32] = 2.0;
  std::vector<int> identity(33);
  for (int i = 0; i < 33; ++i) identity[static_cast<std::size_t>(i)] = i;
  CHECK(order(full) == identity);
  // A foam particle in the middle: it moves to the end, the others close up.
  std::vector<double> middle(5, 1.0);
  middle[2] = 2.0;
  std::vector<int> gap{0, 1, 3, 4};
  gap.resize(32, -1);
  gap.push_back(2);
  CHECK(order(middle) == gap);
}

TEST_CASE("resident layer: what it does not carry is refused, naming the key", "[resident]") {
  auto refusal = [](const std::vector<std::string>& more) {
    try {
      ParticleSimulation sim(seed(2.5e-4, 1e-5, more));
      sim.emulate_resident_layer();
    } catch (const SceneError& e) {
      return std::string(e.what());
    }
    return std::string();
  };
  CHECK(refusal({"sph.density=\"summation\""}).find("key 'sph.density'") != std::string::npos);
  CHECK(refusal({"sph.left_boundary=\"free\""}).find("key 'sph.left_boundary'") !=
        std::string::npos);
  CHECK(refusal({"sph.kernel=\"wendland_c2\""}).find("\"wendland_c2\" is not supported") !=
        std::string::npos);
  CHECK(refusal({}).empty());
}

TEST_CASE("resident layer: an ensemble of scenes, each as if run alone", "[resident]") {
  // Three members with different p_initial and K0 (the points of a study); with Where::host
  // each is stepped by the emulated phases, on the device all in one launch
  // (tests/test_gpu_sph.cpp). Each must end as the CPU operators end it alone.
  std::vector<Scene> scenes;
  for (const char* set : {"sph.p_initial=1.0e7", "sph.p_initial=1.519875e7", "bubble.K0=2e-4"})
    scenes.push_back(seed(5e-4, 5e-5, {set}));
  LayerEnsemble ensemble(scenes, ResidentLayer::Where::host);
  REQUIRE(ensemble.size() == 3);
  std::vector<std::unique_ptr<test::SumsRecorder>> recorders;
  std::vector<Observer*> observers;
  for (std::size_t k = 0; k < scenes.size(); ++k) {
    recorders.push_back(std::make_unique<test::SumsRecorder>(ensemble.member(k)));
    observers.push_back(recorders.back().get());
  }
  ensemble.run(-1, observers);
  for (std::size_t k = 0; k < scenes.size(); ++k) {
    ParticleSimulation alone(scenes[k]);
    test::SumsRecorder alone_sums(alone);
    alone.run_quiet(-1, &alone_sums);
    CHECK(recorders[k]->rows == alone_sums.rows);
    CHECK_FALSE(ensemble.failed(k));
    CHECK(ensemble.steps(k) == alone.scheduler().steps());
    CHECK(test::relative_difference(test::concatenated_fields(ensemble.member(k).store(), compared),
                                    test::concatenated_fields(alone.store(), compared),
                                    compared.size()) == 0.0);
  }
}

TEST_CASE("resident layer: the seed scene at L/1000 to 0.15 ms, the same bits (long)",
          "[.][long]") {
  // Not run by ctest (hidden): the seed scene itself through its first stage changes,
  // build/tests/test_resident_layer "[long]".
  Pair p(seed(5e-5, 1.5e-4, {"dt_out=1e-6"}));
  p.run();
  check_same(p, "seed L/1000 to 0.15 ms");
}
