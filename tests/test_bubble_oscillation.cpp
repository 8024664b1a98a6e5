// Small oscillations of a lone bubble (verification.md, "Bubble alone"), against the closed
// forms of the linearised equations:
//   - Minnaert (Phil. Mag. 16 (1933) 235), with surface tension (e.g. Brennen, "Cavitation and
//     Bubble Dynamics", 1995, ch. 4): omega0^2 = [3 gamma (p0 + 2 sigma/R0) - 2 sigma/R0] /
//     (rho R0^2);
//   - viscous damping of Rayleigh-Plesset: R - R_eq ~ exp(-beta t), beta = 2 mu/(rho R0^2);
//   - acoustic radiation damping of Keller-Miksis: beta = omega0^2 R0/(2 c), from linearising
//     its right-hand side term R/(rho c) dp_B/dt (physics/keller_miksis.hpp).
// A perturbation of 1e-3 in p_g0 about equilibrium; period from successive maxima of R,
// damping from a least-squares fit of log|R - R_eq| at the turning points.
#include <catch2/catch.hpp>
#include <cmath>
#include <cstdio>

#include "physics/keller_miksis.hpp"
#include "physics/rayleigh_plesset.hpp"
#include "test_ode_support.hpp"

using namespace bubbly;
using namespace bubbly::test;

namespace {

constexpr double R0 = 5e-6, rho = 1000.0, p0 = 101325.0, gamma_gas = 1.4;
constexpr double pi = 3.14159265358979323846;

double omega0(double sigma) {
  return std::sqrt((3 * gamma_gas * (p0 + 2 * sigma / R0) - 2 * sigma / R0) / (rho * R0 * R0));
}

// Equilibrium radius of the perturbed bubble, p_g(R) - 2 sigma/R = p0, by Newton.
double equilibrium_radius(const PolytropicGas& g, double sigma) {
  double R = R0;
  for (int i = 0; i < 50; ++i) {
    const double pg = g.p_g0 * std::pow(g.R0 / R, 3 * g.gamma);
    const double F = pg - 2 * sigma / R - p0;
    const double dF = -3 * g.gamma * pg / R + 2 * sigma / (R * R);
    R -= F / dF;
  }
  return R;
}

// Decay rate from the turning points' amplitudes |R - R_eq| (exactly exp(-beta t) for the
// linear damped oscillator).
double decay_rate(const std::vector<TurningPoint>& tp, double R_eq) {
  std::vector<double> t, la;
  for (const auto& p : tp) {
    t.push_back(p.t);
    la.push_back(std::log(std::fabs(p.R - R_eq)));
  }
  const size_t n = t.size();
  double st = 0, sl = 0, stt = 0, stl = 0;
  for (size_t i = 0; i < n; ++i) {
    st += t[i];
    sl += la[i];
    stt += t[i] * t[i];
    stl += t[i] * la[i];
  }
  const double dn = static_cast<double>(n);
  return -(dn * stl - st * sl) / (dn * stt - st * st);
}

const Tolerances<2> tol{1e-10, {1e-10 * R0, 1e-10}};

}  // namespace

TEST_CASE("Minnaert frequency within 0.2%, with and without surface tension",
          "[bubble][oscillation]") {
  for (double sigma : {0.0, 0.0728}) {
    const double p_g0 = (p0 + 2 * sigma / R0) * (1 + 1e-3);
    const RayleighPlessetSystem s{{p_g0, R0, gamma_gas}, {0.0, sigma, 0.0}, rho, {p0}};
    const double T0 = 2 * pi / omega0(sigma);
    for (Method m : {Method::dopri5, Method::rosenbrock, Method::cvode}) {
      const auto tr = run(m, s, R0, 0.0, 10.5 * T0, 2100, tol);
      REQUIRE(tr.status == Status::ok);
      const double T = mean_period(turning_points(tr));
      std::printf("Minnaert, sigma = %g, %s: T/T0 - 1 = %.3e\n", sigma,
                  std::string(ode::method_name(m)).c_str(), T / T0 - 1);
      CHECK(std::fabs(T / T0 - 1) < 2e-3);
    }
  }
}

TEST_CASE("Rayleigh-Plesset viscous damping rate 2 mu/(rho R0^2) within 1%",
          "[bubble][oscillation]") {
  const double mu = 1e-3, sigma = 0.0728;
  const PolytropicGas gas{(p0 + 2 * sigma / R0) * (1 + 1e-3), R0, gamma_gas};
  const RayleighPlessetSystem s{gas, {0.0, sigma, mu}, rho, {p0}};
  const double beta = 2 * mu / (rho * R0 * R0);
  const double T0 = 2 * pi / omega0(sigma);
  for (Method m : {Method::dopri5, Method::rosenbrock, Method::cvode}) {
    const auto tr = run(m, s, R0, 0.0, 10.5 * T0, 2100, tol);
    REQUIRE(tr.status == Status::ok);
    const double b = decay_rate(turning_points(tr), equilibrium_radius(gas, sigma));
    std::printf("RP damping, %s: beta/beta0 - 1 = %.3e\n", std::string(ode::method_name(m)).c_str(),
                b / beta - 1);
    CHECK(std::fabs(b / beta - 1) < 1e-2);
  }
}

TEST_CASE("Keller-Miksis acoustic radiation damping omega0^2 R0/(2c) within 1%",
          "[bubble][oscillation]") {
  const double c = 1500.0;
  const PolytropicGas gas{p0 * (1 + 1e-3), R0, gamma_gas};
  const KellerMiksisSystem s{gas, {}, rho, c, {p0}};
  const double w0 = omega0(0.0);
  const double beta = w0 * w0 * R0 / (2 * c);
  const double T0 = 2 * pi / w0;
  for (Method m : {Method::dopri5, Method::rosenbrock, Method::cvode}) {
    const auto tr = run(m, s, R0, 0.0, 10.5 * T0, 2100, tol);
    REQUIRE(tr.status == Status::ok);
    const double b = decay_rate(turning_points(tr), equilibrium_radius(gas, 0.0));
    std::printf("KM radiation damping, %s: beta/beta0 - 1 = %.3e\n",
                std::string(ode::method_name(m)).c_str(), b / beta - 1);
    CHECK(std::fabs(b / beta - 1) < 1e-2);
  }
}
