// Stiff bubble problems (verification.md, "stiff cases"): the implicit methods (rosenbrock,
// cvode) reach a given accuracy with far fewer steps than the explicit dopri5, whose step is
// bounded by stability (its step count hardly changes with rtol), and all agree.
//   A. Collapse under a pressure step up of 100 atm: a 5 um bubble in equilibrium at 1 atm in a
//      liquid of viscosity 0.1 Pa s (an oil). The collapse is damped within a microsecond and
//      the bubble then sits at its new equilibrium, where the fast ringing mode (period 50 ns)
//      bounds an explicit step. (With water's viscosity, 1e-3 Pa s, the compressed bubble rings
//      for hundreds of periods: that is oscillation, not stiffness, and every method needs
//      about as many steps.)
//   B. Rayleigh-Plesset with high viscosity (10 Pa s, a viscous melt): a 10 um bubble under a
//      step of +1 atm creeps to equilibrium on the slow time 4 mu/(3 gamma p) ~ 50 us while
//      the fast viscous mode, 4 mu/(rho R^2) ~ 4e8 /s, bounds an explicit step.
// References: rosenbrock at rtol 1e-12, checked against cvode at 1e-12, and the closed-form
// final equilibrium radius p_g0 (R0/R)^(3 gamma) - 2 sigma/R = p0 + dp.
#include <catch2/catch.hpp>
#include <cmath>
#include <cstdio>

#include "physics/rayleigh_plesset.hpp"
#include "test_ode_support.hpp"

using namespace bubbly;
using namespace bubbly::test;

namespace {

constexpr double p0 = 101325.0, sigma = 0.0728, rho = 1000.0, gamma_gas = 1.4;

struct StiffCase {
  const char* name;
  double R0, mu, dp, t_end;
  RayleighPlessetSystem system() const {
    return {{p0 + 2 * sigma / R0, R0, gamma_gas}, {0.0, sigma, mu}, rho, {p0, dp}};
  }
  // Outputs spaced logarithmically, so the transient counts as much as the end state.
  std::vector<double> times() const {
    std::vector<double> ts;
    for (double t = t_end * 1e-4; t < t_end * 1.0001; t *= std::sqrt(10.0)) ts.push_back(t);
    return ts;
  }
  double equilibrium_radius() const {  // bisection: F falls monotonically in R
    const double p_g0 = p0 + 2 * sigma / R0;
    auto F = [&](double R) {
      return p_g0 * std::pow(R0 / R, 3 * gamma_gas) - 2 * sigma / R - (p0 + dp);
    };
    double lo = 1e-3 * R0, hi = 10 * R0;
    for (int i = 0; i < 200; ++i) {
      const double mid = 0.5 * (lo + hi);
      (F(mid) > 0 ? lo : hi) = mid;
    }
    return 0.5 * (lo + hi);
  }
};

struct Result {
  std::vector<double> R;
  Stats stats;
  bool ok = true;
};

Result run_at(Method m, const StiffCase& c, double rtol) {
  Result res;
  const auto s = c.system();
  double y[2] = {c.R0, 0.0}, h = 0.0, t = 0.0;
  Status status = Status::ok;
  StepControl ctl;
  ctl.max_steps = 5000000;
  for (double t1 : c.times()) {
    const auto r = ode::integrate_batch(
        m, [&](long) { return s; }, 1, t, t1, {y, 1, &h, &status},
        scaled_tolerances(rtol, c.R0, 1.0), ctl);
    res.stats += r.stats;
    if (!r.ok()) {
      res.ok = false;
      return res;
    }
    res.R.push_back(y[0]);
    t = t1;
  }
  return res;
}

double max_error(const Result& r, const Result& ref) {
  double e = 0;
  for (size_t k = 0; k < ref.R.size(); ++k) e = std::fmax(e, std::fabs(r.R[k] / ref.R[k] - 1));
  return e;
}

void check_stiff_case(const StiffCase& c) {
  const Result ref = run_at(Method::rosenbrock, c, 1e-12);
  const Result ref_cvode = run_at(Method::cvode, c, 1e-12);
  REQUIRE(ref.ok);
  REQUIRE(ref_cvode.ok);
  CHECK(max_error(ref_cvode, ref) < 1e-9);
  const double R_eq = c.equilibrium_radius();
  std::printf("%s: R(t_end)/R_eq - 1 = %.2e\n", c.name, ref.R.back() / R_eq - 1);
  CHECK(std::fabs(ref.R.back() / R_eq - 1) < 1e-8);

  // For each method, the loosest rtol that reaches 1e-6 relative in R at every output.
  const double target = 1e-6;
  long steps_needed[3] = {0, 0, 0};
  const Method methods[3] = {Method::dopri5, Method::rosenbrock, Method::cvode};
  for (int i = 0; i < 3; ++i) {
    for (double rtol = 1e-3; rtol > 1e-12; rtol *= 0.1) {
      const Result r = run_at(methods[i], c, rtol);
      REQUIRE(r.ok);
      const double e = max_error(r, ref);
      std::printf("%s %-10s rtol %.0e: error %.2e, steps %ld, RHS %ld, Jacobians %ld\n", c.name,
                  std::string(ode::method_name(methods[i])).c_str(), rtol, e, r.stats.steps,
                  r.stats.rhs_evals, r.stats.jac_evals);
      if (e <= target) {
        steps_needed[i] = r.stats.steps;
        break;
      }
    }
    REQUIRE(steps_needed[i] > 0);
  }
  std::printf(
      "%s: steps for 1e-6: dopri5 %ld, rosenbrock %ld (%.0fx fewer), cvode %ld (%.0fx "
      "fewer)\n",
      c.name, steps_needed[0], steps_needed[1],
      static_cast<double>(steps_needed[0]) / static_cast<double>(steps_needed[1]), steps_needed[2],
      static_cast<double>(steps_needed[0]) / static_cast<double>(steps_needed[2]));
  CHECK(5 * steps_needed[1] <= steps_needed[0]);
  CHECK(5 * steps_needed[2] <= steps_needed[0]);

  // Stability, not accuracy, sets dopri5's step: 10^4 in rtol changes its steps by < 10%.
  const long loose = run_at(Method::dopri5, c, 1e-4).stats.steps;
  const long tight = run_at(Method::dopri5, c, 1e-8).stats.steps;
  CHECK(static_cast<double>(tight) < 1.1 * static_cast<double>(loose));

  // All agree at tight tolerance.
  for (Method m : methods) CHECK(max_error(run_at(m, c, 1e-10), ref) < 1e-8);
}

}  // namespace

TEST_CASE("stiff: collapse under a 100 atm pressure step", "[ode][stiff]") {
  check_stiff_case({"collapse 100 atm", 5e-6, 0.1, 100 * p0, 1e-4});
}

TEST_CASE("stiff: high-viscosity Rayleigh-Plesset", "[ode][stiff]") {
  check_stiff_case({"viscous RP", 1e-5, 10.0, p0, 1e-3});
}
