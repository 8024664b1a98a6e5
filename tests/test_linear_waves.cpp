// Linear waves in the bubbly liquid (verification.md): the equilibrium (Wood) sound speed at
// 1 atm, on the Lagrangian grid (kind "grid") with the full bubble dynamics. Outside reference:
// Wood's relation 1/(rho c^2) = K/(gamma p) + (1 - K)/(rho_l c_l^2) (A. B. Wood, A Textbook of
// Sound, 1930), evaluated here and against verification.md's numbers.
#include <algorithm>
#include <catch2/catch.hpp>
#include <cmath>
#include <iostream>
#include <numeric>

#include "framework/grid_scene.hpp"
#include "physics/tait.hpp"
#include "support.hpp"

using namespace bubbly;

namespace {

constexpr double pa = 101325.0, gamma_air = 1.4;

double wood_speed(double K) {
  const Tait t = Tait::from(TaitParams{});
  const double rho_l = tait_density(t, pa), c_l = tait_sound_speed(t, rho_l);
  const double rho = rho_l * (1.0 - K);
  return 1.0 / std::sqrt(rho * (K / (gamma_air * pa) + (1.0 - K) / (rho_l * c_l * c_l)));
}

/// Where p, scanned from the free end, last stays below the midpoint of a jump from p1 to pa.
struct HalfPoint : Observer {
  HalfPoint(const ParticleStore& s, double p_initial, double layer)
      : store(s), p1(p_initial), length(layer) {}
  void snapshot(double t) override {
    const std::size_t n = store.size();
    const double *x = store.data("x"), *p = store.data("p");
    std::vector<std::size_t> order(n);
    std::iota(order.begin(), order.end(), 0);
    std::sort(order.begin(), order.end(), [&](auto a, auto b) { return x[a] < x[b]; });
    const double half = 0.5 * (p1 + pa);
    for (std::size_t k = 1; k < n; ++k) {
      const std::size_t i = order[k - 1], j = order[k];
      if (p[i] >= half && p[j] < half) {
        const double s = (half - p[i]) / (p[j] - p[i]);
        times.push_back(t);
        depth.push_back(length - (x[i] + s * (x[j] - x[i])));
        return;
      }
    }
  }
  const ParticleStore& store;
  double p1, length;
  std::vector<double> times, depth;
};

}  // namespace

TEST_CASE("Wood speed at 1 atm for K0 = 1e-4, 1e-3, 1e-2", "[waves][wood]") {
  // verification.md's values, then the relation itself
  CHECK(wood_speed(1e-4) == Approx(932.8).epsilon(1e-3));
  CHECK(wood_speed(1e-3) == Approx(365.5).epsilon(1e-3));
  CHECK(wood_speed(1e-2) == Approx(119.3).epsilon(1e-3));
  // A weak release (1% of an atmosphere) into the layer at rest: a step holds every frequency,
  // but its midpoint travels at the low-frequency, equilibrium speed once the wave has run many
  // bubble-resonance wavelengths (f0 = 0.65 MHz for R0 = 5 um at 1 atm); the precursor at the
  // frozen speed and the ringing behind are on either side of it. The speed is the slope of
  // the midpoint's depth between the first and the last snapshot.
  struct Case {
    double K0, length;
    long cells;
    double t0, t1;
  };
  for (const Case c : {Case{1e-4, 0.1, 1000, 2e-5, 8e-5}, Case{1e-3, 0.04, 800, 2e-5, 8e-5},
                       Case{1e-2, 0.02, 800, 4e-5, 1.4e-4}}) {
    const double p1 = 1.01 * pa;
    GridSimulation sim(test::scene_from(fmt::format(
        R"(
kind = "grid"
t_end = {t1:.17g}
times = [{t0:.17g}, {t1:.17g}]
[grid]
length = {L:.17g}
cells = {n}
p_initial = {p1:.17g}
p_ambient = {pa:.17g}
[eos]
closure = "three_stage"
[bubble]
K0 = {K0:.17g}
[integrator]
integrator = "dopri5"
rtol = 1e-6
)",
        fmt::arg("t0", c.t0), fmt::arg("t1", c.t1), fmt::arg("L", c.length), fmt::arg("n", c.cells),
        fmt::arg("p1", p1), fmt::arg("pa", pa), fmt::arg("K0", c.K0))));
    HalfPoint half(sim.store(), p1, c.length);
    sim.run_quiet(&half);
    REQUIRE(half.times.size() == 2);
    const double speed = (half.depth[1] - half.depth[0]) / (half.times[1] - half.times[0]);
    std::cout << fmt::format("K0 = {:g}: midpoint speed {:.2f} m/s, Wood {:.2f} m/s ({:+.2f}%)\n",
                             c.K0, speed, wood_speed(c.K0),
                             100.0 * (speed / wood_speed(c.K0) - 1.0));
    INFO("K0 = " << c.K0);
    CHECK(speed == Approx(wood_speed(c.K0)).epsilon(0.02));
  }
}
