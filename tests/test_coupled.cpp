// The coupled bubbly layer (the seed scene, model.md §5) against numbers from outside the code:
// the equilibrium simple-wave velocity (recomputed here by quadrature of the Wood relation),
// the wall's impulse (p1 - pa) t, and the front position of the acoustic head. Last, a property
// of the framework rather than of the physics: runs on threads of one process take the bits
// each takes alone.
#include <catch2/catch.hpp>
#include <cmath>
#include <cstdlib>
#include <fstream>
#include <functional>
#include <iostream>
#include <memory>
#include <sstream>
#include <vector>

#include "command.hpp"
#include "physics/tait.hpp"
#include "support.hpp"

using namespace bubbly;

namespace {

constexpr double length = 0.05, p1 = 1.519875e7, pa = 101325.0, K0 = 1e-4, gamma_air = 1.4;

std::string seed_scene(double spacing, double t_end) {
  return test::seed_layer(spacing, t_end, "three_stage");
}

/// The equilibrium simple-wave velocity behind a release from p1 to pa: u = int dp / (rho c_e)
/// = int sqrt(-dV/dp) dp, with the mixture's specific volume along adiabatic bubble growth in
/// pressure equilibrium, V(p) = 1/rho_l(p) + (K0/rho1) (p1/p)^(1/gamma) (Wood's relation in
/// integral form; van Wijngaarden 1968). Composite Simpson in log p.
double equilibrium_release_velocity() {
  const Tait t = Tait::from(TaitParams{});
  const double rho_l1 = tait_density(t, p1);
  const double rho1 = rho_l1 * (1.0 - K0);
  auto dVdp = [&](double p) {
    const double rho_l = tait_density(t, p), c_l = tait_sound_speed(t, rho_l);
    return -1.0 / (rho_l * rho_l * c_l * c_l) - K0 / rho1 / gamma_air *
                                                    std::pow(p1, 1.0 / gamma_air) *
                                                    std::pow(p, -1.0 / gamma_air - 1.0);
  };
  const int n = 20000;
  const double a = std::log(pa), b = std::log(p1), h = (b - a) / n;
  double s = 0.0;
  for (int i = 0; i <= n; ++i) {
    const double p = std::exp(a + i * h);
    const double w = (i == 0 || i == n) ? 1.0 : (i % 2 ? 4.0 : 2.0);
    s += w * std::sqrt(-dVdp(p)) * p;  // dp = p d(log p)
  }
  return s * h / 3.0;
}

}  // namespace

TEST_CASE("the bubbles matter: velocity 2 mm from the free boundary at 10 us", "[coupled]") {
  const double exact = equilibrium_release_velocity();
  REQUIRE(exact == Approx(11.28).margin(0.01));  // model.md §5
  ParticleSimulation sim(test::scene_from(seed_scene(length / 1000, 1e-5)));
  sim.run_quiet();
  const double* v = sim.store().data("v");
  const double* x = sim.store().data("x");
  // Interpolate v at the Eulerian point 2 mm inside the initial free boundary.
  double v2 = 0.0;
  for (std::size_t k = 1; k < sim.store().size(); ++k)
    if (x[k] >= length - 0.002) {
      const double s = (length - 0.002 - x[k - 1]) / (x[k] - x[k - 1]);
      v2 = v[k - 1] + s * (v[k] - v[k - 1]);
      break;
    }
  std::cout << fmt::format(
      "velocity 2 mm from the free boundary at 10 us: {:.4f} m/s (equilibrium "
      "simple wave {:.4f}, no bubbles 9.933)\n",
      v2, exact);
  CHECK(v2 == Approx(exact).epsilon(0.03));
  // and clearly not the liquid's value: the bubbles carry the difference
  CHECK(v2 > 9.933 * 1.1);
}

TEST_CASE("coupled layer: the wall's impulse and the decompression front at 10 us", "[coupled]") {
  ParticleSimulation sim(test::scene_from(seed_scene(length / 1000, 1e-5)));
  sim.run_quiet();
  const Sums s = sim.sums();
  auto sum = [&](const char* name) {
    for (const auto& [k, v] : s)
      if (k == std::string(name)) return v;
    return 0.0 / 0.0;
  };
  const double t = 1e-5;
  const double mass_mean = sum("momentum") / sum("mass");
  const double exact = (p1 - pa) * t / sum("mass");
  std::cout << fmt::format("mass-mean velocity {:.5f} m/s, (p1 - pa) t / M = {:.5f}\n", mass_mean,
                           exact);
  CHECK(exact == Approx(3.00).margin(0.005));
  CHECK(mass_mean == Approx(exact).epsilon(0.01));
  CHECK(std::abs(sum("momentum") - sum("wall_impulse") - sum("ambient_impulse")) <=
        1e-11 * sum("wall_impulse"));
  // The front: the farthest point from the free boundary where p has fallen by 5% of the jump.
  const double* p = sim.store().data("p");
  const double* x = sim.store().data("x");
  double front = 0.0;
  for (std::size_t k = 0; k < sim.store().size(); ++k)
    if (p[k] < p1 - 0.05 * (p1 - pa)) {
      front = length - x[k];
      break;
    }
  std::cout << fmt::format("decompression front at 10 us: {:.4f} cm from the free boundary\n",
                           100 * front);
  CHECK(std::abs(front - 0.0153) < 0.001);
}

TEST_CASE("a scene without bubbles has no bubble fields and no bubble step", "[coupled]") {
  ParticleSimulation liquid(test::scene_from(test::seed_liquid_layer(1e-3, 1e-6)));
  for (const char* f : {"R", "Rdot", "K", "K_interp", "stage", "p_gas", "h_bubble"})
    CHECK_FALSE(liquid.store().has(f));
  CHECK_FALSE(liquid.scene().is_active("bubble"));
  CHECK_FALSE(liquid.scene().is_active("integrator"));
  ParticleSimulation bubbly(test::scene_from(seed_scene(1e-3, 1e-6)));
  for (const char* f : {"R", "Rdot", "K", "K_interp", "stage", "p_gas"})
    CHECK(bubbly.store().has(f));
  // model (1) alone has a gas concentration but no bubbles
  ParticleSimulation two(
      test::scene_from(test::seed_liquid_layer(1e-3, 1e-6), {"eos.closure=two_phase"}));
  CHECK(two.store().has("K"));
  CHECK(two.store().has("K_interp"));
  CHECK_FALSE(two.store().has("R"));
  CHECK_FALSE(two.store().has("stage"));
}

namespace {

/// v, p and R of every particle after a short coupled run at Courant number `cfl`.
std::vector<double> coupled_state(const std::string& splitting, double cfl) {
  // A layer at rest at 1 atm whose bubbles start ringing (R' = 1 m/s): the medium's pressure
  // oscillates with them and the free boundary radiates, all smooth in time (a release would
  // start with a jump, where any time integrator loses its order).
  ParticleSimulation sim(test::scene_from(
      seed_scene(length / 250, 1.5e-6),
      {"sph.splitting=" + splitting, fmt::format("sph.cfl={}", cfl), "integrator.rtol=1e-11",
       "dt_out=1.5e-6", "sph.p_initial=101325.0", "bubble.Rdot0=1.0"}));
  sim.run_quiet();
  return test::concatenated_fields(sim.store(), {"v", "p", "R"});
}

}  // namespace

TEST_CASE("splitting order: Lie first and Strang second", "[coupled][order]") {
  // The same short coupled run (1.5 us: several bubble periods) with the step
  // refined through the Courant number (0.2, 0.1, 0.05), against a step 32 times finer, bubbles
  // integrated to rtol 1e-11 so that only the splitting and the hydrodynamic step are measured.
  for (const std::string splitting : {"lie", "strang"}) {
    const auto ref = coupled_state(splitting, 0.2 / 32);
    std::vector<double> dts, errs;
    for (double cfl : {0.2, 0.1, 0.05}) {
      dts.push_back(cfl);
      errs.push_back(test::relative_difference(coupled_state(splitting, cfl), ref));
    }
    const double order = test::fitted_order(dts, errs);
    std::cout << fmt::format("{} splitting: errors {:.3e} {:.3e} {:.3e}, observed order {:.2f}\n",
                             splitting, errs[0], errs[1], errs[2], order);
    INFO(splitting);
    if (splitting == "lie") {
      CHECK(order > 0.8);
      CHECK(order < 1.4);
    } else {
      CHECK(order > 1.7);
    }
  }
}

TEST_CASE("holding rho in the bubble step is stable where holding p is not",
          "[coupled][coupling]") {
  // The counter-example of docs/gas-concentration.md: at 200 particles the hydrodynamic step
  // (about 4e-8 s) is a fair fraction of the period of the bubbles' coupling to the liquid's
  // compression (omega^2 = omega0^2 + 3 K c_l^2 / R^2, model.md §2). With rho frozen that
  // coupling is inside the bubble's own ODE, integrated to its tolerance; with p frozen it is
  // left to the splitting, explicitly, and the energy grows without bound.
  auto total_energy = [](const ParticleSimulation& s) { return test::total_energy(s.sums()); };
  for (const std::string coupling : {"frozen_density", "frozen_pressure"}) {
    ParticleSimulation sim(test::scene_from(seed_scene(length / 200, 6e-5),
                                            {"bubble.coupling=" + coupling, "dt_out=1e-6"}));
    const double e0 = total_energy(sim);
    double e_max = e0;
    struct Watch : Observer {
      const ParticleSimulation& sim;
      double& e_max;
      decltype(total_energy)& energy;
      Watch(const ParticleSimulation& s, double& e, decltype(total_energy)& f)
          : sim(s), e_max(e), energy(f) {}
      void series(double) override { e_max = std::max(e_max, energy(sim)); }
    } watch(sim, e_max, total_energy);
    bool failed = false;
    try {
      sim.run_quiet(-1, &watch);
    } catch (const RunFailure& f) {
      failed = true;
      std::cout << fmt::format("{}: {}\n", coupling, f.what());
    }
    std::cout << fmt::format("{} at 200 particles: largest energy {:.4g} x the initial\n", coupling,
                             e_max / e0);
    INFO(coupling);
    if (coupling == "frozen_density") {
      CHECK_FALSE(failed);
      CHECK(e_max <= e0 * 1.005);
    } else {
      CHECK(e_max > 1.5 * e0);
    }
  }
}

TEST_CASE("coupled energy budget never grows", "[coupled][energy]") {
  // verification.md: kinetic + liquid elastic + gas + bubble kinetic energy, less the work of
  // the ambient pressure, can only be dissipated (by the artificial viscosity). 60 us covers
  // the release, the reflection at the wall (33 us) and the first switches to stage 2.
  ParticleSimulation sim(test::scene_from(seed_scene(length / 1000, 6e-5), {"dt_out=1e-6"}));
  test::SumsRecorder rec(sim);
  sim.run_quiet(-1, &rec);
  std::vector<double> e;
  for (std::size_t k = 0; k < rec.rows.size(); ++k) e.push_back(rec.energy(k));
  double worst = 0.0;
  for (std::size_t k = 1; k < e.size(); ++k) worst = std::max(worst, (e[k] - e[k - 1]) / e[0]);
  std::cout << fmt::format(
      "coupled energy {:.6e} -> {:.6e} J/m^2 over 60 us; largest rise "
      "between rows {:.2e} of E0\n",
      e.front(), e.back(), worst);
  CHECK(e.back() < e.front());
  CHECK(worst < 1e-6);  // the time-truncation level of docs/sph-formulation.md
}

TEST_CASE("seed scene at low resolution against its stored answer", "[coupled][regression]") {
  // Stored once the physical checks above passed (tests/data/regression/README.md). The scene:
  // the seed layer at L/500 to 50 us (the release, the reflection at the wall, the first
  // switches to stage 2). Tolerance: 1e-9 relative to each field's largest value, meant to
  // catch a change of the physics or numerics; even a change in the last bit of the bubbles'
  // right-hand sides exceeds it (the adaptive steps and the liquid's stiffness take it up:
  // tests/data/regression/README.md measures how far).
  // An unexplained difference is a bug, not a reason to store a new answer.
  ParticleSimulation sim(test::scene_from(seed_scene(length / 500, 5e-5)));
  sim.run_quiet();
  const std::string path =
      std::string(BUBBLY_SOURCE_DIR) + "/tests/data/regression/seed_L500_50us.csv";
  const char* fields[] = {"x", "v", "p", "K", "R", "stage"};
  const std::size_t n = sim.store().size();
  if (std::getenv("BUBBLY_WRITE_REFERENCE")) {
    std::ofstream out(path);
    out << "particle,x,v,p,K,R,stage\n";
    for (std::size_t i = 0; i < n; i += 10) {
      out << i;
      for (const char* f : fields) out << fmt::format(",{:.17g}", sim.store().data(f)[i]);
      out << "\n";
    }
    WARN("wrote " << path);
    return;
  }
  std::ifstream in(path);
  REQUIRE(in.good());
  std::string line;
  std::getline(in, line);
  std::vector<double> scale(6, 0.0);
  for (int f = 0; f < 6; ++f)
    for (std::size_t i = 0; i < n; ++i)
      scale[static_cast<std::size_t>(f)] =
          std::max(scale[static_cast<std::size_t>(f)], std::abs(sim.store().data(fields[f])[i]));
  int rows = 0;
  while (std::getline(in, line)) {
    std::stringstream s(line);
    std::string cell;
    std::getline(s, cell, ',');
    const auto i = static_cast<std::size_t>(std::stol(cell));
    for (int f = 0; f < 6; ++f) {
      std::getline(s, cell, ',');
      const double stored = std::stod(cell), now = sim.store().data(fields[f])[i];
      INFO("particle " << i << " field " << fields[f]);
      CHECK(std::abs(now - stored) <= 1e-9 * scale[static_cast<std::size_t>(f)]);
    }
    ++rows;
  }
  CHECK(rows == 50);
}

TEST_CASE("the jumps of K and p at the stage switches of the seed scene are bounded",
          "[coupled][stages]") {
  // The seed scene at L/500 to 150 us through the command line; stages.csv records every
  // switch (the first ones, 1 -> 2 at the wall, come after the reflection, about 93 us).
  // Bounds from outside the code: (a) K is continuous up to the liquid's strain between its
  // pressure before the switch and the foam's after, |dK| <= (1 - K) |p_before - p_after| /
  // (rho0 c0^2) (the Tait law linearised; 1% margin for its curvature); (b) the foam's
  // pressure is the bubbles' gas expanded adiabatically from p1 to K_switch, p1 (K0 rho0
  // (1 - K_switch) / (rho1 K_switch))^gamma = 263.5 Pa, to the mixture's strain (2%); (c) the
  // liquid's pressure before the switch lies within the flow's range, |p| < p1.
  const std::string dir = "test_coupled_jumps";
  const auto r = test::run_bubbly(
      "run " + std::string(BUBBLY_SOURCE_DIR) + "/cases/decompression_1d.toml -o " + dir +
      " --set sph.spacing=1e-4 --set t_end=1.5e-4 --set 'times=[1e-4]' --set 'sph.probes=[0]' "
      "--quiet");
  REQUIRE(r.code == 0);
  std::ifstream in(dir + "/stages.csv");
  REQUIRE(in.good());
  std::string line;
  std::getline(in, line);
  const double rho1 = tait_density(Tait::from(TaitParams{}), p1) * (1.0 - K0);
  const double p_foam = p1 * std::pow(K0 * 1000.0 * 0.8 / (rho1 * 0.2), gamma_air);
  int switches = 0;
  double worst_dK = 0.0;
  while (std::getline(in, line)) {
    std::vector<double> f;
    std::stringstream s(line);
    for (std::string cell; std::getline(s, cell, ',');) f.push_back(std::stod(cell));
    REQUIRE(f.size() == 8);
    if (f[2] != 1.0) continue;
    const double K_before = f[4], K_after = f[5], p_before = f[6], p_after = f[7];
    INFO("switch at t = " << f[0] << " of particle " << f[1]);
    CHECK(std::abs(K_after - K_before) <=
          1.01 * (1.0 - K_before) * std::abs(p_before - p_after) / (1000.0 * 1500.0 * 1500.0));
    CHECK(p_after == Approx(p_foam).epsilon(0.02));
    CHECK(std::abs(p_before) < p1);
    worst_dK = std::max(worst_dK, std::abs(K_after - K_before));
    ++switches;
  }
  std::cout << fmt::format(
      "{} switches 1 -> 2 by 150 us, |dK| at most {:.3g}; foam pressure "
      "expected {:.1f} Pa\n",
      switches, worst_dK, p_foam);
  CHECK(switches > 0);
}

TEST_CASE("simulations on threads of one process each take the bits they take alone", "[coupled]") {
  // The framework keeps no global state (design.md), so independent runs may share a process:
  // tests/test_gpu_sph.cpp runs the CPU's perturbed runs of its yardstick so. L/200 to 0.7 ms,
  // through foam and lone particles, with the initial pressure moved by 0 to 3 ulps.
  const auto scene = [](int ulps) {
    return test::scene_from(seed_scene(2.5e-4, 7e-4), {"dt_out=1e-6", test::ulps_away(ulps, p1)});
  };
  const auto fields = [](ParticleSimulation& sim) {
    return test::concatenated_fields(sim.store(), {"x", "v", "rho", "p", "R", "Rdot", "K"});
  };
  std::vector<std::vector<double>> alone;
  for (int ulps = 0; ulps < 4; ++ulps) {
    ParticleSimulation sim(scene(ulps));
    sim.run_quiet();
    alone.push_back(fields(sim));
  }
  std::vector<std::unique_ptr<ParticleSimulation>> sims;
  for (int ulps = 0; ulps < 4; ++ulps)
    sims.push_back(std::make_unique<ParticleSimulation>(scene(ulps)));
  std::vector<std::function<void()>> runs;
  for (auto& sim : sims) runs.push_back([&sim] { sim->run_quiet(); });
  test::run_on_threads(runs);
  for (int ulps = 0; ulps < 4; ++ulps) {
    INFO(ulps << " ulps up");
    CHECK(fields(*sims[static_cast<std::size_t>(ulps)]) == alone[static_cast<std::size_t>(ulps)]);
  }
  // The four runs end apart (the yardstick's premise), so the comparison tells them apart.
  CHECK(alone[0] != alone[1]);
}
