// Observed order of the SPH time integrators: the same particles at the same time, with the
// time step refined (through the Courant number) against a much finer step. Both schemes are
// second order in time (Hairer, Lubich & Wanner, Geometric Numerical Integration, 2006, §I.1
// for Stormer-Verlet; the midpoint predictor-corrector by its Taylor expansion).
#include <catch2/catch.hpp>
#include <cmath>
#include <iostream>

#include "support.hpp"

using namespace bubbly;

namespace {

std::vector<double> velocities(const std::string& integrator, double cfl) {
  // A short release of a coarse layer: smooth in time (no particle crossing), 2 us.
  ParticleSimulation sim(test::scene_from(
      test::seed_liquid_layer(2e-4, 2e-6),
      {"dt_out=2e-6", "sph.time_integrator=" + integrator, fmt::format("sph.cfl={}", cfl)}));
  sim.run_quiet();
  const double* v = sim.store().data("v");
  return {v, v + sim.store().size()};
}

}  // namespace

TEST_CASE("SPH time integrators are second order", "[sph][order]") {
  for (const std::string integrator : {"predictor_corrector", "verlet"}) {
    const std::vector<double> ref = velocities(integrator, 0.4 / 64);
    std::vector<double> dts, errs;
    for (double cfl : {0.4, 0.2, 0.1}) {
      const std::vector<double> v = velocities(integrator, cfl);
      double err = 0.0;
      for (std::size_t i = 0; i < v.size(); ++i) err = std::max(err, std::abs(v[i] - ref[i]));
      dts.push_back(cfl);
      errs.push_back(err);
    }
    const double order = test::fitted_order(dts, errs);
    std::cout << fmt::format("{}: max |dv| {:.3e} {:.3e} {:.3e} m/s, observed order {:.2f}\n",
                             integrator, errs[0], errs[1], errs[2], order);
    INFO(integrator);
    CHECK(order > 1.8);
    CHECK(order < 2.3);
  }
}
