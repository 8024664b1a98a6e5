// The Tait law against its closed form and the numbers of model.md §2.
#include <catch2/catch.hpp>
#include <cmath>

#include "physics/tait.hpp"

using namespace bubbly;

TEST_CASE("Tait pressure, density and sound speed", "[eos]") {
  const Tait t = Tait::from(TaitParams{});  // water: p_ref 1 atm, rho0 1000, c0 1500, n 7
  CHECK(t.B == Approx(1000.0 * 1500.0 * 1500.0 / 7.0));
  CHECK(tait_pressure(t, 1000.0) == Approx(101325.0));
  const double p1 = 150 * 101325.0;
  const double rho1 = tait_density(t, p1);
  // model.md §2: 1006.58 kg/m^3 and 1529.8 m/s at 150 atm.
  CHECK(rho1 == Approx(1006.58).margin(0.005));
  CHECK(tait_sound_speed(t, rho1) == Approx(1529.8).margin(0.05));
  CHECK(tait_pressure(t, rho1) == Approx(p1).epsilon(1e-13));
  // Closed form with std::pow, independent of the integer-power path.
  for (double r : {990.0, 1000.0, 1003.0, 1010.0}) {
    CHECK(tait_pressure(t, r) ==
          Approx(101325.0 + t.B * (std::pow(r / 1000.0, 7.0) - 1.0)).epsilon(1e-13));
    const double e = 1e-4;
    const double dpdr = (tait_pressure(t, r + e) - tait_pressure(t, r - e)) / (2 * e);
    CHECK(tait_sound_speed(t, r) * tait_sound_speed(t, r) == Approx(dpdr).epsilon(1e-7));
  }
}

TEST_CASE("integer powers: the straight forms of 6 and 7 are the squarings' bits", "[eos]") {
  // integer_power takes k = 6 and 7 without its loop; the products must be the loop's, in its
  // order (written out here as the squaring algorithm runs them), and agree with std::pow (the
  // closed form) to rounding, for every k the Tait law takes as integer (1 ... 16).
  const auto squarings = [](double x, int k) {
    double r = 1.0;
    for (; k > 0; k >>= 1, x *= x)
      if (k & 1) r *= x;
    return r;
  };
  for (const double x : {0.97, 1.0, 1.0065820919, 1.1, 0.5, 3.0, 1.0 + 1e-12}) {
    for (int k = 0; k <= 16; ++k) {
      CHECK(integer_power(x, k) == squarings(x, k));
      CHECK(integer_power(x, k) == Approx(std::pow(x, k)).epsilon(1e-15));
    }
  }
}

TEST_CASE("the liquid at a pressure: density and sound speed in one log and one exp", "[eos]") {
  // tait_liquid_at_pressure against the inverse of the law (tait_density, a pow) and the sound
  // speed at that density (tait_sound_speed, an integer power): the same closed form of
  // model.md §2, written two ways, from deep tension (1 kPa) to 1500 atm, n = 7 and n = 7.15.
  for (const double n : {7.0, 7.15}) {
    const Tait t = Tait::from(TaitParams{101325.0, 1000.0, 1500.0, n});
    for (const double p : {1e3, 1e5, 101325.0, 1.519875e7, 1.5e8}) {
      const TaitLiquid l = tait_liquid_at_pressure(t, p);
      const double rho_l = tait_density(t, p), c_l = tait_sound_speed(t, rho_l);
      CHECK(l.rho_l == Approx(rho_l).epsilon(1e-14));
      CHECK(l.c2 == Approx(c_l * c_l).epsilon(1e-13));
    }
  }
}

TEST_CASE("Tait law with a non-integer exponent", "[eos]") {
  const Tait t = Tait::from(TaitParams{101325.0, 1000.0, 1500.0, 7.15});
  CHECK(t.n_integer == -1);
  const double r = 1004.0;
  CHECK(tait_pressure(t, r) ==
        Approx(101325.0 + t.B * (std::pow(r / 1000.0, 7.15) - 1.0)).epsilon(1e-13));
  CHECK(tait_sound_speed(t, r) == Approx(1500.0 * std::pow(r / 1000.0, 3.075)).epsilon(1e-13));
}

TEST_CASE("Tait specific energy is the integral of (p - p_out)/rho^2", "[eos]") {
  const Tait t = Tait::from(TaitParams{});
  const double p_out = 101325.0;
  for (double rho : {995.0, 1000.0, 1006.58}) {
    // Composite Simpson of (p - p_out)/rho^2 from rho0 to rho.
    const int n = 2000;
    const double a = 1000.0, h = (rho - a) / n;
    double s = 0.0;
    for (int i = 0; i <= n; ++i) {
      const double r = a + i * h;
      const double w = (i == 0 || i == n) ? 1.0 : (i % 2 ? 4.0 : 2.0);
      s += w * (tait_pressure(t, r) - p_out) / (r * r);
    }
    s *= h / 3.0;
    CHECK(tait_specific_energy(t, rho, p_out) == Approx(s).epsilon(1e-10).margin(1e-12));
  }
}

#include "framework/closures.hpp"
#include "framework/fields.hpp"

TEST_CASE("cut-off closure: Tait in compression, p_void in tension", "[eos]") {
  // model.md §2: p = p_ref + B((rho/rho0)^n - 1) for rho >= rho0, p = p_void below.
  const Tait t = Tait::from(TaitParams{});
  CutoffClosure cutoff(t, 2500.0);
  ParticleStore store;
  store.declare("test", {{{"rho", "kg/m^3", 1, true, ""}, Access::write}});
  store.declare(cutoff.name(), cutoff.fields());
  store.allocate(3, "test");
  double* rho = store.data("rho");
  rho[0] = 999.0, rho[1] = 1000.0, rho[2] = 1006.58;
  cutoff.bind(store);
  cutoff.evaluate(3);
  const double* p = store.data("p");
  CHECK(p[0] == 2500.0);
  CHECK(p[1] == Approx(101325.0));
  CHECK(p[2] == Approx(tait_pressure(t, 1006.58)));
  // In tension the signal speed stays that of the liquid, so the CFL bound does not relax.
  CHECK(store.data("c")[0] == Approx(1500.0));
  // Its energy is the work of p_void against the outside pressure below rho0.
  CHECK(cutoff.specific_energy(0, 101325.0) ==
        Approx((2500.0 - 101325.0) * (1.0 / 1000.0 - 1.0 / 999.0)));
}
