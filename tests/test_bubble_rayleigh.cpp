// Rayleigh collapse (verification.md, "Bubble alone"): a nearly empty bubble of radius R0 at
// rest in liquid of density rho under a pressure difference dp.
//   - Time of minimum radius: Rayleigh (Phil. Mag. 34 (1917) 94) t_c = xi R0 sqrt(rho/dp),
//     xi = sqrt(3/2) int_0^1 x^(3/2) / sqrt(1 - x^3) dx = sqrt(3/2) B(5/6, 1/2)/3 = 0.91468.
//   - R(t) against the exact empty-bubble quadrature
//     t(R) = sqrt(3 rho/(2 dp)) int_R^R0 dr / sqrt((R0/r)^3 - 1).
// With p_g0/dp = 1e-6 the gas shifts both by far less than the tolerances checked.
#include <catch2/catch.hpp>
#include <cmath>
#include <cstdio>

#include "physics/rayleigh.hpp"
#include "test_ode_support.hpp"

using namespace bubbly;
using namespace bubbly::test;

namespace {

constexpr double R0 = 5e-6, rho = 1000.0, dp = 1e5;

double rayleigh_xi() {
  return std::sqrt(1.5) * std::tgamma(5.0 / 6) * std::tgamma(0.5) / std::tgamma(4.0 / 3) / 3;
}

// t(R) of the empty bubble. With r = R0 (1 - s^2) the integrand has no singularity at r = R0:
// dr / sqrt((R0/r)^3 - 1) = 2 R0 (1 - s^2)^(3/2) / sqrt(3 - 3 s^2 + s^4) ds.
double empty_bubble_time(double R, int panels = 64) {
  const double s_max = std::sqrt(1 - R / R0);
  const double I = integrate(
      [](double s) {
        const double u = 1 - s * s;
        return 2 * R0 * u * std::sqrt(u) / std::sqrt(3 - 3 * s * s + s * s * s * s);
      },
      0.0, s_max, panels);
  return std::sqrt(1.5 * rho / dp) * I;
}

RayleighSystem collapse_system(double gas_ratio) {
  return RayleighSystem{{gas_ratio * dp, R0, 1.4}, 0.0, rho, {dp}};
}

// Tight tolerances: R falls to about 1e-10 m at the minimum, where R' reaches 1e8 m/s.
Tolerances<2> tight() { return {1e-10, {1e-22, 1e-10}}; }

// Time of the minimum radius: bracket the sign change of R' on an output grid, then refine the
// bracket from the state at its left end.
double time_of_minimum(Method m, const RayleighSystem& s, double t_guess) {
  double t_a = 0.0, t_b = 1.5 * t_guess;
  double ya[2] = {R0, 0.0}, ha = 0.0;
  for (int level = 0; level < 4; ++level) {
    double y[2] = {ya[0], ya[1]}, h = ha;
    ode::Status status = ode::Status::ok;
    const ode::BatchArrays a{y, 1, &h, &status};
    const int n = 200;
    bool found = false;
    for (int k = 1; k <= n && !found; ++k) {
      const double t0 = t_a + (t_b - t_a) * (k - 1) / n, t1 = t_a + (t_b - t_a) * k / n;
      const double keep[2] = {y[0], y[1]}, keep_h = h;
      const auto r = ode::integrate_batch(m, [&](long) { return s; }, 1, t0, t1, a, tight(), {});
      REQUIRE(r.ok());
      if (y[1] >= 0.0) {
        ya[0] = keep[0];
        ya[1] = keep[1];
        ha = keep_h;
        t_a = t0;
        t_b = t1;
        found = true;
      }
    }
    REQUIRE(found);
  }
  return 0.5 * (t_a + t_b);
}

}  // namespace

TEST_CASE("Rayleigh's collapse constant and the empty-bubble quadrature agree",
          "[bubble][rayleigh]") {
  const double xi = rayleigh_xi();
  CHECK(xi == Approx(0.91468).margin(5e-6));
  // At R = 0 the integrand goes as (1 - s^2)^(3/2) at the end point, where Gauss-Legendre
  // converges only algebraically: many panels. Above 0.2 R0 (the range tested below) it is
  // smooth and 64 panels give round-off.
  CHECK(empty_bubble_time(0.0, 20000) == Approx(xi * R0 * std::sqrt(rho / dp)).epsilon(1e-9));
  CHECK(empty_bubble_time(0.2 * R0, 64) == Approx(empty_bubble_time(0.2 * R0, 512)).epsilon(1e-14));
}

TEST_CASE("Rayleigh collapse: time of minimum radius within 0.2%", "[bubble][rayleigh]") {
  const double t_c = rayleigh_xi() * R0 * std::sqrt(rho / dp);
  const auto s = collapse_system(1e-6);
  for (Method m : {Method::dopri5, Method::rosenbrock, Method::cvode}) {
    const double t_min = time_of_minimum(m, s, t_c);
    INFO(ode::method_name(m) << ": t_min/t_c - 1 = " << t_min / t_c - 1);
    std::printf("Rayleigh collapse, p_g0/dp = 1e-6, %s: t_min/t_c - 1 = %.3e\n",
                std::string(ode::method_name(m)).c_str(), t_min / t_c - 1);
    CHECK(std::fabs(t_min / t_c - 1) < 2e-3);
  }
  // verification.md: the gas delays the minimum by about 0.1% at p_g0/dp = 1e-3.
  const double shift = time_of_minimum(Method::dopri5, collapse_system(1e-3), t_c) / t_c - 1;
  std::printf("Rayleigh collapse, p_g0/dp = 1e-3: t_min/t_c - 1 = %.3e\n", shift);
  CHECK(shift > 0.5e-3);
  CHECK(shift < 1.5e-3);
}

TEST_CASE("Rayleigh collapse: R(t) against the exact quadrature down to 0.2 R0",
          "[bubble][rayleigh]") {
  // With p_g0/dp = 1e-6 the gas itself moves R(t) by about 4e-5 at 0.2 R0 (verification.md);
  // an empty bubble (p_g0 = 0, admissible down to R = 0) shows the integrators' own error.
  for (double gas_ratio : {1e-6, 0.0}) {
    const auto s = collapse_system(gas_ratio);
    for (Method m : {Method::dopri5, Method::rosenbrock, Method::cvode}) {
      double y[2] = {R0, 0.0}, h = 0.0, t = 0.0, worst = 0.0;
      ode::Status status = ode::Status::ok;
      const ode::BatchArrays a{y, 1, &h, &status};
      for (double x = 0.9; x > 0.15; x -= 0.1) {
        const double t_R = empty_bubble_time(x * R0);
        const auto r = ode::integrate_batch(m, [&](long) { return s; }, 1, t, t_R, a, tight(), {});
        REQUIRE(r.ok());
        t = t_R;
        worst = std::fmax(worst, std::fabs(y[0] / (x * R0) - 1));
      }
      std::printf("Rayleigh R(t) vs quadrature, p_g0/dp = %g, %s: max relative error %.3e\n",
                  gas_ratio, std::string(ode::method_name(m)).c_str(), worst);
      if (gas_ratio > 0) {
        CHECK(worst < 1e-4);
      } else if (m == Method::cvode) {
        // BDF's global error on this accelerating collapse runs at about 3e3 rtol: SUNDIALS's
        // CVODE called directly (difference-quotient Jacobian, no stop time) gives the same
        // 3e-7, falling at a log-log slope of about 0.85 with rtol.
        CHECK(worst < 1e-6);
      } else {
        CHECK(worst < 1e-7);
      }
    }
  }
}
