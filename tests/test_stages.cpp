// The decisions of the three-stage scheme (docs/gas-concentration.md), each checked on one
// particle driven through its stages with a stand-in for the hydrodynamics that sets the
// density, its rate and the neighbour count. Outside references: model (1) (K = 1 - rho/rho0,
// seed §2), the polytropic gas law for p_void, and the stage-3 laws written in closed form.
#include <catch2/catch.hpp>
#include <cmath>
#include <iostream>
#include <sstream>

#include "framework/gas_phase.hpp"
#include "physics/ikw_particle.hpp"
#include "physics/three_stage.hpp"
#include "support.hpp"

using namespace bubbly;

namespace {

/// The hydrodynamics as the gas phase sees it: density, its rate, neighbours.
class ScriptedHydro final : public SphOperator {
 public:
  explicit ScriptedHydro(std::size_t n) : n_(n), rate_(n, 0.0), neighbours_(n, 2) {}
  std::string name() const override { return "scripted"; }
  std::vector<FieldUse> fields() const override {
    return {{{"rho", "kg/m^3", 1, true, ""}, Access::write},
            {{"m", "kg", 1, true, ""}, Access::write},
            {{"x", "m", 1, true, ""}, Access::write},
            {{"v", "m/s", 1, true, ""}, Access::write}};
  }
  void bind(ParticleStore& s) override {
    rho = s.data("rho");
    m = s.data("m");
    x = s.data("x");
    v = s.data("v");
  }
  void advance(double, double) override {}
  std::size_t particle_count() const override { return n_; }
  double smoothing_length() const override { return 1e-4; }
  double wall_impulse() const override { return 0.0; }
  double ambient_impulse() const override { return 0.0; }
  double lattice_gradient_moment() const override { return 1.0; }
  void summation_density(double* out) const override { std::copy(rho, rho + n_, out); }
  void interpolate(const double* f, double* out) const override { std::copy(f, f + n_, out); }
  const int* neighbour_counts() const override { return neighbours_.data(); }
  const double* density_rate() const override { return rate_.data(); }

  double* rho = nullptr;
  double* m = nullptr;
  double* x = nullptr;
  double* v = nullptr;
  std::size_t n_;
  std::vector<double> rate_;
  std::vector<int> neighbours_;
};

struct OneParticle {
  explicit OneParticle(const std::string& law = "linear", const std::string& rate = "cell") {
    const Scene scene =
        test::scene_from(R"(
kind = "sph"
t_end = 1e-3
[sph]
length = 0.05
spacing = 5e-5
p_initial = 1.519875e7
[eos]
closure = "three_stage"
)",
                         {"bubble.stage3_law=" + law, "bubble.stage3_rate=" + rate});
    settings = GasPhaseSettings::from_scene(scene);
    closure = std::make_unique<ThreeStageClosure>(settings);
    gas = std::make_unique<GasPhaseOperator>(settings, *closure, hydro);
    store.declare(hydro.name(), hydro.fields());
    store.declare(closure->name(), closure->fields());
    store.declare(gas->name(), gas->fields());
    store.allocate(1, "test");
    hydro.bind(store);
    closure->bind(store);
    gas->bind(store);
    gas->initialise(0.0);
    hydro.rho[0] = ikw_initial_density(settings.ikw);
    hydro.m[0] = hydro.rho[0] * 5e-5;
    hydro.x[0] = 2.5e-5;
  }
  double field(const char* f) const { return store.data(f)[0]; }
  void set(const char* f, double v) { store.data(f)[0] = v; }
  /// One step of dt in stage 2: K follows `rate` (model (1): rho = rho0 (1 - K)).
  void foam_step(double& t, double dt, double rate) {
    const double rho0 = settings.ikw.liquid.rho0;
    const double K = 1.0 - hydro.rho[0] / rho0 + rate * dt;
    hydro.rho[0] = rho0 * (1.0 - K);
    hydro.rate_[0] = -rho0 * rate;
    gas->advance(t, dt);
    t += dt;
    gas->finish_step(t);
  }

  ScriptedHydro hydro{1};
  GasPhaseSettings settings;
  std::unique_ptr<ThreeStageClosure> closure;
  std::unique_ptr<GasPhaseOperator> gas;
  ParticleStore store;
};

std::vector<std::string> split(const std::string& row) {
  std::vector<std::string> out;
  std::stringstream s(row);
  for (std::string cell; std::getline(s, cell, ',');) out.push_back(cell);
  return out;
}

/// The filtered rate stage 3 freezes when the particle separates at t_sep after a K rate that
/// decays as its neighbours recede, rate(t) = r0 exp(-t / T), stepped with dt.
double frozen_rate(double dt) {
  OneParticle p("linear", "continuity");
  p.set("stage", stage_foam);
  const double rho0 = p.settings.ikw.liquid.rho0;
  p.hydro.rho[0] = rho0 * (1.0 - 0.25);
  const double r0 = 2e4, T = 2e-6, t_sep = 5e-6;
  double t = 0.0;
  while (t < t_sep - 0.5 * dt) p.foam_step(t, dt, r0 * std::exp(-t / T));
  p.hydro.neighbours_[0] = 0;
  p.foam_step(t, dt, r0 * std::exp(-t / T));
  REQUIRE(p.field("stage") == stage_lone);
  return p.field("Kdot");
}

}  // namespace

TEST_CASE("stage 1 to 2 at K_switch: K nearly continuous, the pressure jump recorded", "[stages]") {
  OneParticle p;
  // Grow the bubble until K(R) passes K_switch (0.2) in a liquid in slight tension (rho_l a
  // little below rho0, as where the seed scene's particles switch).
  p.hydro.rho[0] = 0.7999 * 1000.0;
  const IkwParticleSystem sys = p.closure->medium().at_density(p.hydro.rho[0]);
  const double R_switch = std::cbrt(0.2001 / sys.k_coef);
  p.set("R", R_switch);
  p.gas->finish_step(1e-6);
  REQUIRE(p.field("stage") == stage_foam);
  const EventTable* e = p.gas->events();
  REQUIRE(e->rows.size() == 1);
  const auto row = split(e->rows[0]);
  const double K_before = std::stod(row[4]), K_after = std::stod(row[5]);
  const double p_after = std::stod(row[7]);
  // Model (1) with the particle's gas (p_void = gas): gas and liquid at one pressure, the gas
  // polytropic from its initial state, p = p_g0 (K0 rho / (rho1 K))^gamma, the liquid on the
  // Tait law at that pressure, K = 1 - rho / rho_l(p).
  CHECK(K_before == Approx(0.2001).epsilon(1e-9));
  const double rho1 = ikw_initial_density(p.settings.ikw);
  const Tait& tait = p.closure->medium().tait;
  CHECK(p_after ==
        Approx(p.settings.ikw.p1 * std::pow(1e-4 * p.hydro.rho[0] / (rho1 * K_after), 1.4))
            .epsilon(1e-9));
  CHECK(K_after == Approx(1.0 - p.hydro.rho[0] / tait_density(tait, p_after)).epsilon(1e-9));
  // At a few hundred Pa the liquid is at rho0 to 5e-5: this is the seed's model (1), K = 1 -
  // rho/rho0, to that, and the jump in K is the liquid's strain at the switch, from rho_l to
  // rho_l(p): (1 - K) (rho_l(p) - rho_l) / rho_l(p) (here -3.6e-5).
  CHECK(std::abs(K_after - (1.0 - p.hydro.rho[0] / 1000.0)) < 5e-5);
  const double rho_l = p.hydro.rho[0] / (1.0 - K_before);
  const double rho_lp = tait_density(tait, p_after);
  CHECK(K_after - K_before == Approx((1.0 - K_before) * (rho_lp - rho_l) / rho_lp).epsilon(1e-6));
  CHECK(std::abs(K_after - K_before) < 1e-3);
  // and that is the gas pressure the bubble had at the switch (the same gas, the same law), to
  // gamma times the relative jump of K
  CHECK(p_after == Approx(sys.gas_pressure(R_switch)).epsilon(2e-3));
}

TEST_CASE(
    "stage 2 to 3 when the last neighbour leaves; the filtered continuity rate does not depend on "
    "the step",
    "[stages]") {
  const double coarse = frozen_rate(2e-8), fine = frozen_rate(1e-8);
  std::cout << fmt::format("frozen stage-3 rate: {:.6e} 1/s at dt = 2e-8 s, {:.6e} at 1e-8 s\n",
                           coarse, fine);
  CHECK(coarse == Approx(fine).epsilon(0.05));
  CHECK(coarse > 0.0);
}

TEST_CASE("stage 3 follows its law as written, and returns to 2 when neighbours come back",
          "[stages]") {
  for (const std::string law : {"linear", "hyperbolic"}) {
    OneParticle p(law, "continuity");
    p.set("stage", stage_foam);
    p.hydro.rho[0] = 1000.0 * (1.0 - 0.3);
    p.set("Kdot", 1e4);
    p.hydro.rate_[0] = -1000.0 * 1e4;  // the filter sees the same rate: Kdot stays 1e4
    double t = 1e-5;
    p.gas->finish_step(t);  // neighbours present: stays in stage 2
    REQUIRE(p.field("stage") == stage_foam);
    REQUIRE(p.field("Kdot") == Approx(1e4));
    p.hydro.neighbours_[0] = 0;
    p.gas->finish_step(t);
    REQUIRE(p.field("stage") == stage_lone);
    const double K3 = p.field("K"), rate = p.field("Kdot");
    CHECK(K3 == Approx(0.3).margin(5e-5));  // model (1), the liquid at rho0 to 5e-5
    INFO(law);
    // Steps of uneven length: the law is evaluated from t3, not integrated.
    for (double dt : {1e-7, 3e-6, 2e-5, 5e-5}) {
      p.gas->advance(t, dt);
      t += dt;
      p.gas->finish_step(t);
      const double s = t - 1e-5;
      const double expected = law == "linear" ? std::min(K3 + rate * s, p.settings.k_cap)
                                              : 1.0 - (1.0 - K3) / (1.0 + rate * s / (1.0 - K3));
      CHECK(p.field("K") == Approx(expected).epsilon(1e-13));
      CHECK(p.field("K") < 1.0);
    }
    // The linear law has reached 1 by now (K3 + rate s = 0.3 + 0.73) and is held just below;
    // the hyperbolic one approaches 1 without reaching it.
    // A lone particle has nobody to signal to: its sound speed stays the liquid's, so that a K
    // near 1 (c_l / (1 - K) -> inf) does not stop the layer's clock.
    CHECK(p.field("c") == Approx(1500.0));
    if (law == "linear") {
      CHECK(p.field("K") == p.settings.k_cap);
    } else {
      CHECK(p.field("K") < 0.7);
    }
    // A neighbour comes back: model (1) again, from the particle's density.
    p.hydro.neighbours_[0] = 1;
    p.gas->finish_step(t);
    CHECK(p.field("stage") == stage_foam);
    CHECK(p.field("K") == Approx(0.3).margin(5e-5));
  }
}

TEST_CASE("the cell rate of K: the expansion between the nearest particles", "[stages]") {
  // One particle next to the wall: its cell runs from its mirror image (-x, -v) to itself
  // (it is the outermost), so dK/dt = (1 - K) (2 v) / (2 x), whatever the continuity rate.
  OneParticle p;
  p.hydro.rho[0] = 1000.0 * (1.0 - 0.25);
  const IkwParticleSystem sys = p.closure->medium().at_density(p.hydro.rho[0]);
  p.set("R", std::cbrt(0.2001 / sys.k_coef));
  p.hydro.rate_[0] = -1000.0 * 3e4;
  p.hydro.x[0] = 1e-4;
  p.hydro.v[0] = 2.0;
  p.gas->finish_step(1e-6);
  REQUIRE(p.field("stage") == stage_foam);
  const double K = p.field("K");
  CHECK(K == Approx(0.25).margin(5e-5));
  CHECK(p.field("Kdot") == Approx((1.0 - K) * 2.0 / 1e-4).epsilon(1e-12));
  // Then filtered over rate_window: a steady cell rate passes unchanged.
  for (int k = 2; k <= 10; ++k) p.gas->finish_step(k * 1e-6);
  CHECK(p.field("Kdot") == Approx((1.0 - K) * 2.0 / 1e-4).epsilon(1e-12));
}

TEST_CASE("the kinematic stage-3 rate of the seed layer does not depend on the step",
          "[stages][scene]") {
  // The seed layer at L/200 to 0.8 ms: after the reflection the particles at the wall go to
  // stage 2 and separate, the one at the wall losing its last neighbour after about 0.54 ms.
  // The rate it keeps is its cell's expansion (1 - K) dv/dx between its nearest particles,
  // filtered over rate_window; halving the step must leave it within 5% (the issue's
  // measure). The later separations further in are not compared: those particles, at a few
  // tens of Pa, move almost force-free and whether and when each loses its last neighbour is
  // sensitive to the step itself (docs/gas-concentration.md).
  auto wall_particle = [](double cfl) {
    ParticleSimulation sim(test::scene_from(test::seed_layer(0.05 / 200, 8e-4, "three_stage"),
                                            {fmt::format("sph.cfl={}", cfl)}));
    sim.run_quiet();
    REQUIRE(sim.store().data("stage")[0] == stage_lone);
    return std::pair{sim.store().data("Kdot")[0], sim.store().data("t3")[0]};
  };
  const auto [coarse, t_coarse] = wall_particle(0.3);
  const auto [fine, t_fine] = wall_particle(0.15);
  std::cout << fmt::format(
      "particle 0 alone at {:.4e} s, rate {:.5e} 1/s (cfl 0.3); at "
      "{:.4e} s, {:.5e} 1/s (cfl 0.15)\n",
      t_coarse, coarse, t_fine, fine);
  CHECK(coarse > 0.0);
  CHECK(coarse == Approx(fine).epsilon(0.05));
}

TEST_CASE("the foam's pressure: the root of its mixture equation in a few Newton steps",
          "[stages]") {
  // Model (1) with the particle's own gas (physics/three_stage.hpp): p solves
  //     1/rho = 1/rho_l(p) + (K0/rho1) (p_g0/p)^(1/gamma)
  // with the Tait liquid rho_l(p) = rho0 (1 + (p - p_ref)/B)^(1/n). The check is that
  // equation, written here with std::pow: its residual changes sign across the answer. The
  // starts are a little off the root on either side, as a particle's last pressure is; from
  // such starts Newton's method converges quadratically, and the solver once took up to 43
  // evaluations there (a converged step that rounded to the bracket's end was bisected). It
  // stops where the next step, estimated from the last two, would be below s's rounding: 2 to
  // 4 evaluations from these starts (3 to 8 while it took that step too).
  const IkwParams seed;
  const Tait t = Tait::from(seed.liquid);
  const VoidGas gas{equilibrium_gas_pressure(seed.wall, seed.p1, seed.R0), seed.K0,
                    ikw_initial_density(seed), seed.gamma};
  auto residual = [&](double rho, double p) {
    const double rho_l = t.rho0 * std::pow(1.0 + (p - t.p_ref) / t.B, 1.0 / t.n);
    return 1.0 / rho_l + gas.K0 / gas.rho1 * std::pow(gas.p_g0 / p, 1.0 / gas.gamma) - 1.0 / rho;
  };
  // Expanded foam (K 0.2 to 0.9) and foam struck back nearly to the liquid (K 1e-3, 4e-4).
  for (double rho : {799.0, 700.0, 100.0, 999.0, 1000.5}) {
    const double root = foam_equilibrium(t, gas, rho, 263.0).p;
    for (double off : {0.9, 0.99, 0.999, 1.001, 1.01, 1.1}) {
      INFO("rho " << rho << " kg/m^3, start " << off << " p");
      const FoamState f = foam_equilibrium(t, gas, rho, off * root);
      CHECK(f.evaluations <= 5);
      CHECK(residual(rho, f.p * (1.0 - 1e-12)) > 0.0);
      CHECK(residual(rho, f.p * (1.0 + 1e-12)) < 0.0);
      CHECK(f.K == Approx(rho * gas.K0 / gas.rho1 * std::pow(gas.p_g0 / f.p, 1.0 / gas.gamma))
                       .epsilon(1e-12));
    }
  }
}
