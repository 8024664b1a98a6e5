// The release of the seed layer without bubbles against the exact simple-wave solution of the
// Tait law (physics/tait_simple_wave.hpp; Courant & Friedrichs 1948): model.md §5 gives the
// plateau 9.933 m/s and the fan between 1.490 and 1.530 cm from the free boundary at 10 us.
#include <catch2/catch.hpp>
#include <cmath>
#include <iostream>

#include "physics/tait_simple_wave.hpp"
#include "support.hpp"

using namespace bubbly;

namespace {

constexpr double length = 0.05, t_end = 1e-5, p1 = 1.519875e7, pa = 101325.0;

struct ReleaseResult {
  double l1;         ///< integral of |v - v_exact| dx over the layer, m^2/s
  double plateau;    ///< mean v 2..8 mm from the initial free boundary
  double half_point; ///< distance from the initial free boundary where v = plateau/2
};

ReleaseResult run_release(double spacing, const std::string& extra_key = "") {
  std::vector<std::string> sets;
  if (!extra_key.empty()) sets.push_back(extra_key);
  ParticleSimulation sim(test::scene_from(test::seed_liquid_layer(spacing, t_end), sets));
  sim.run_quiet();
  REQUIRE(sim.scheduler().time() == t_end);
  const Tait tait = tait_from_scene(sim.scene());
  const TaitRelease exact = TaitRelease::from(tait, p1, pa);
  const std::size_t n = sim.store().size();
  const double* x = sim.store().data("x");
  const double* v = sim.store().data("v");
  ReleaseResult r{0.0, 0.0, 0.0};
  double plateau_n = 0;
  for (std::size_t i = 0; i < n; ++i) {
    const double d = length - x[i];
    r.l1 += std::abs(v[i] - tait_release_velocity(exact, d, t_end)) * spacing;
    if (d > 0.002 && d < 0.008) r.plateau += v[i], ++plateau_n;
  }
  r.plateau /= plateau_n;
  // Walk from the wall toward the free boundary to the first particle above half the plateau,
  // and interpolate linearly between it and the one before.
  for (std::size_t i = 1; i < n; ++i)
    if (v[i] >= 0.5 * r.plateau) {
      const double s = (0.5 * r.plateau - v[i - 1]) / (v[i] - v[i - 1]);
      r.half_point = length - (x[i - 1] + s * (x[i] - x[i - 1]));
      break;
    }
  return r;
}

}  // namespace

TEST_CASE("release fan: plateau, half-plateau point and convergence against the exact wave",
          "[sph][release]") {
  const Tait tait = Tait::from(TaitParams{});
  const TaitRelease exact = TaitRelease::from(tait, p1, pa);
  REQUIRE(exact.u_out == Approx(9.933).margin(5e-4));  // model.md §5
  REQUIRE(exact.tail_speed() == Approx(1490.1).margin(0.05));
  // Exact half-plateau point: u = u_out/2 where c = c1 - (n-1) u / 2; d = (c - u) t.
  const double u_half = 0.5 * exact.u_out;
  const double exact_half = (exact.c1 - 3.0 * u_half - u_half) * t_end;
  REQUIRE(exact_half == Approx(0.01510).margin(1e-5));

  std::vector<double> spacing, l1;
  for (double k : {1000.0, 2000.0, 4000.0}) {
    const ReleaseResult r = run_release(length / k);
    spacing.push_back(length / k);
    l1.push_back(r.l1);
    std::cout << fmt::format("release L/{:.0f}: plateau {:.5f} m/s, half point {:.4f} cm, L1(v) "
                             "{:.4e} m^2/s\n",
                             k, r.plateau, 100 * r.half_point, r.l1);
    if (k == 2000.0) {
      CHECK(r.plateau == Approx(exact.u_out).epsilon(0.01));
      CHECK(std::abs(r.half_point - exact_half) < 0.3e-3);
    }
  }
  const double order = test::fitted_order(spacing, l1);
  std::cout << fmt::format("release: fitted order of the L1 error of v: {:.3f}\n", order);
  CHECK(order >= 0.5);
}

TEST_CASE("release with Wendland C2 and with the symplectic integrator", "[sph][release]") {
  const Tait tait = Tait::from(TaitParams{});
  const TaitRelease exact = TaitRelease::from(tait, p1, pa);
  for (const char* key : {"sph.kernel=wendland_c2", "sph.time_integrator=verlet"}) {
    const ReleaseResult r = run_release(length / 2000, key);
    INFO(key);
    CHECK(r.plateau == Approx(exact.u_out).epsilon(0.01));
    CHECK(std::abs(r.half_point - 0.01510) < 0.3e-3);
  }
}

TEST_CASE("summation density fails the release at the free surface (model.md §7)",
          "[sph][release]") {
  // Not a property to keep but the reason continuity density drives the dynamics: the
  // free-surface deficit of summation density is hundreds of atmospheres with the stiff Tait
  // law. This documents the trap; if it ever stops failing, the formulation note is stale.
  const Tait tait = Tait::from(TaitParams{});
  const TaitRelease exact = TaitRelease::from(tait, p1, pa);
  const ReleaseResult r = run_release(length / 1000, "sph.density=summation");
  const ReleaseResult c = run_release(length / 1000);
  std::cout << fmt::format("summation density: plateau {:.3f} m/s; continuity {:.3f} m/s\n",
                           r.plateau, c.plateau);
  CHECK(std::abs(c.plateau - exact.u_out) < 0.01 * exact.u_out);
  CHECK(std::abs(r.plateau - exact.u_out) > 3 * std::abs(c.plateau - exact.u_out));
}
