// Observed order of the fixed-step methods (verification.md, "tolerance proportionality"):
// rk4 4, dopri5 in fixed-step mode 5, and rosenbrock (RODAS4) in fixed-step mode 4, on the
// rho-frozen IKW particle, frozen 0.1% below its initial density: a smooth nonlinear ringing
// between 5.0 and 5.4 um, where the asymptotic range starts at a few steps per period (the 1%
// case's sharp turn at R0 keeps dopri5 pre-asymptotic down to the error floor).
// The reference is closed form: on the first expansion from rest at R0, the time to reach R is
// the quadrature t(R) of test_ode_support.hpp. After each step j (time t_j = j h, radius R_j)
// the error is the radius error that the time error makes, |t(R_j) - t_j| R'_j / R_j, and its
// maximum over the expansion is fitted against h. (Not the energy after a full period: over a
// closed orbit the leading energy error of rk4 cancels and it shows order 5.) The step sizes
// keep each method above the quadrature's error floor, about 1e-14.
#include <catch2/catch.hpp>
#include <cmath>
#include <cstdio>

#include "physics/ikw_particle.hpp"
#include "test_ode_support.hpp"

using namespace bubbly;
using namespace bubbly::test;

TEST_CASE("fixed-step methods show their nominal order", "[ode][order]") {
  const IkwParams params;
  const auto sys = IkwParticleSystem::make(params, 0.999 * ikw_initial_density(params));
  const double R_max = ikw_max_radius(sys);
  // Up to 95% of the rise, where t(R) is still far from its square-root end at R_max.
  const double t_end = ikw_time_to_radius(sys, params.R0 + 0.95 * (R_max - params.R0));

  struct Case {
    Method method;
    int order;
    std::vector<int> steps;  // over [0, t_end]
  };
  const std::vector<Case> cases = {{Method::rk4, 4, {20, 40, 80, 160, 320}},
                                   {Method::dopri5, 5, {10, 20, 40, 80}},
                                   {Method::rosenbrock, 4, {20, 40, 80, 160, 320}}};
  for (const Case& c : cases) {
    std::vector<double> hs, errors;
    for (int n : c.steps) {
      const double h_fixed = t_end / n;
      double y[2] = {params.R0, 0.0}, h = 0.0, err = 0.0;
      Status status = Status::ok;
      StepControl ctl;
      ctl.fixed_step = h_fixed;
      const Tolerances<2> unused{0.0, {0.0, 0.0}};
      long steps = 0;
      for (int j = 1; j <= n; ++j) {  // one step per call, to see every step's state
        const auto r = ode::integrate_batch(
            c.method, [&](long) { return sys; }, 1, (j - 1) * h_fixed, j * h_fixed,
            {y, 1, &h, &status}, unused, ctl);
        REQUIRE(r.ok());
        steps += r.stats.steps;
        REQUIRE(y[1] > 0.0);
        const double t_R = ikw_time_to_radius(sys, y[0]);
        err = std::fmax(err, std::fabs(t_R - j * h_fixed) * y[1] / y[0]);
      }
      CHECK(steps == n);
      hs.push_back(h_fixed);
      errors.push_back(err);
    }
    const double p = log_log_slope(hs, errors);
    std::printf("order of %-10s fixed step: errors %.2e ... %.2e, fitted order %.3f\n",
                std::string(ode::method_name(c.method)).c_str(), errors.front(), errors.back(), p);
    INFO(ode::method_name(c.method));
    CHECK(std::fabs(p - c.order) < 0.25);
  }
}
