// The rho-frozen IKW particle system (model.md §2; verification.md, "frozen-rho particle
// system" and "tolerance proportionality"): seed defaults, mixture density frozen 1% below its
// initial value rho_l1 (1 - K0), so the liquid goes into tension and the bubble rings.
//   - Its turning points and period against the closed-form potential I(R)
//     (test_ode_support.hpp): R_max solves I(R) = 0, T = 2 int dR / sqrt(2 I(R)/R^3).
//   - Every adaptive integrator's error against a 1e-12 reference, and (dopri5, rosenbrock) the
//     drift of the energy invariant, falling in proportion to rtol: fitted log-log slope >= 0.8
//     over rtol 1e-4 ... 1e-10. CVODE's BDF is variable order: only its error is fitted.
#include <catch2/catch.hpp>
#include <cmath>
#include <cstdio>

#include "physics/ikw_particle.hpp"
#include "test_ode_support.hpp"

using namespace bubbly;
using namespace bubbly::test;

namespace {

const IkwParams params{};
const double rho_frozen = 0.99 * ikw_initial_density(params);
const IkwParticleSystem sys = IkwParticleSystem::make(params, rho_frozen);

// Tolerances asked as one number: atol scaled with rtol by R0 and 1 m/s (|R'| reaches 80 m/s).
Tolerances<2> tolerances(double rtol) { return scaled_tolerances(rtol, params.R0, 1.0); }

constexpr double t_end = 5e-6;  // about 7.7 periods
constexpr int n_out = 20;

const Trajectory& reference() {
  static const Trajectory ref =
      run(Method::dopri5, sys, params.R0, 0.0, t_end, n_out, tolerances(1e-12));
  return ref;
}

double max_relative_error(const Trajectory& tr, const Trajectory& ref) {
  double e = 0;
  for (size_t k = 0; k < tr.R.size(); ++k) e = std::fmax(e, std::fabs(tr.R[k] / ref.R[k] - 1));
  return e;
}

// Largest |E(t) - E(0)| over the outputs, relative to the largest kinetic term 1/2 R^3 R'^2.
double energy_drift(const Trajectory& tr) {
  const double y0[2] = {tr.R[0], tr.Rdot[0]};
  const double E0 = ikw_energy(sys, y0);
  double drift = 0, kin = 0;
  for (size_t k = 0; k < tr.R.size(); ++k) {
    const double y[2] = {tr.R[k], tr.Rdot[k]};
    drift = std::fmax(drift, std::fabs(ikw_energy(sys, y) - E0));
    kin = std::fmax(kin, 0.5 * y[0] * y[0] * y[0] * y[1] * y[1]);
  }
  return drift / kin;
}

}  // namespace

TEST_CASE("IKW particle rings between 5.0 and 21 um with period 0.65 us", "[bubble][ikw]") {
  const double R_max = ikw_max_radius(sys);
  const double T = ikw_period(sys, R_max);
  std::printf("IKW frozen rho: closed form R_max = %.6f um, period = %.6f us\n", R_max * 1e6,
              T * 1e6);
  CHECK(R_max == Approx(21e-6).margin(0.5e-6));
  CHECK(T == Approx(0.65e-6).margin(0.01e-6));

  // Turning points from Hermite interpolation of the samples: at 20000 samples its own error
  // at the sharp minima is 6e-11 (it falls 16-fold per halving of the interval).
  const auto tr = run(Method::dopri5, sys, params.R0, 0.0, t_end, 20000, tolerances(1e-11));
  REQUIRE(tr.status == Status::ok);
  const auto tp = turning_points(tr);
  double worst_max = 0, worst_min = 0;
  for (const auto& p : tp) {
    if (p.maximum)
      worst_max = std::fmax(worst_max, std::fabs(p.R / R_max - 1));
    else
      worst_min = std::fmax(worst_min, std::fabs(p.R / params.R0 - 1));
  }
  const double T_num = mean_period(tp);
  std::printf(
      "IKW frozen rho, dopri5 1e-11: R_max error %.2e, R_min error %.2e, period %.7f us "
      "(error %.2e)\n",
      worst_max, worst_min, T_num * 1e6, T_num / T - 1);
  CHECK(tp.size() >= 14);
  CHECK(worst_max < 1e-8);
  CHECK(worst_min < 1e-9);
  CHECK(std::fabs(T_num / T - 1) < 1e-7);
}

TEST_CASE("IKW particle: the 1e-12 reference agrees across methods", "[bubble][ikw]") {
  const auto other = run(Method::rosenbrock, sys, params.R0, 0.0, t_end, n_out, tolerances(1e-12));
  REQUIRE(other.status == Status::ok);
  REQUIRE(reference().status == Status::ok);
  const double e = max_relative_error(other, reference());
  std::printf("IKW reference: dopri5 vs rosenbrock at rtol 1e-12: %.2e\n", e);
  CHECK(e < 1e-9);
}

struct Sweep {
  std::vector<double> rtols = {1e-4, 1e-5, 1e-6, 1e-7, 1e-8, 1e-9, 1e-10};
  std::vector<double> errors, drifts;
  double error_slope = 0, drift_slope = 0;
};

Sweep sweep(Method m) {
  Sweep s;
  for (double rtol : s.rtols) {
    const auto tr = run(m, sys, params.R0, 0.0, t_end, n_out, tolerances(rtol));
    REQUIRE(tr.status == Status::ok);
    s.errors.push_back(max_relative_error(tr, reference()));
    s.drifts.push_back(energy_drift(tr));
    std::printf("IKW %-10s rtol %.0e: error %.2e, energy drift %.2e, steps %ld\n",
                std::string(ode::method_name(m)).c_str(), rtol, s.errors.back(), s.drifts.back(),
                tr.stats.steps);
  }
  s.error_slope = log_log_slope(s.rtols, s.errors);
  s.drift_slope = log_log_slope(s.rtols, s.drifts);
  std::printf("IKW %-10s slopes: error %.3f, energy drift %.3f\n",
              std::string(ode::method_name(m)).c_str(), s.error_slope, s.drift_slope);
  return s;
}

TEST_CASE("IKW particle: dopri5 and rosenbrock error and energy drift fall in proportion to rtol",
          "[bubble][ikw]") {
  for (Method m : {Method::dopri5, Method::rosenbrock}) {
    const Sweep s = sweep(m);
    INFO(ode::method_name(m));
    CHECK(s.error_slope >= 0.8);
    CHECK(s.drift_slope >= 0.8);
  }
}

// CVODE is tested on its error against tolerance only, as verification.md asks of a variable-
// order BDF: CVODE controls the local error per step, and its BDF runs at order
// q <= 5, so its global error goes as rtol^(q/(q+1)) at best: 0.71 here. SUNDIALS's CVODE run
// directly on the same system (no restarts, difference-quotient Jacobian) gives 0.75; capped at
// order 4 it gives 0.83, at order 3 0.62. dopri5 and rosenbrock propagate their higher-order
// solution and fit 0.86 and 1.3.
TEST_CASE("IKW particle: cvode error falls with rtol", "[bubble][ikw]") {
  const Sweep s = sweep(Method::cvode);
  for (size_t k = 1; k < s.errors.size(); ++k) CHECK(s.errors[k] < s.errors[k - 1]);
  CHECK(s.errors.back() < 1e-5);
}

// The gas pressure about a reference radius (IkwParticleSystem::about, the binomial series of
// (1 + u)^(-3 gamma) within its reach) against the power in long double: p_g(R_ref) (R /
// R_ref)^(-3 gamma) by powl, with the reference's own p_g as the system holds it. The series'
// remainder is held below 2^-59 of the sum, so what is left is its rounding: the sum's last add
// and the product with p_g(R_ref), each at most 2^-53 of its result (half an ulp, for a result
// just above a power of two), and the terms' and u's, |a u| < 0.03 times as much.
TEST_CASE("IKW particle: the gas pressure about a radius is the power's to rounding",
          "[bubble][ikw]") {
  for (const double gamma : {1.0, 1.4, 5.0 / 3.0, 3.0, 10.0}) {
    IkwParams p = params;
    p.gamma = gamma;
    const IkwParticleSystem base = IkwParticleSystem::make(p, rho_frozen);
    const double reach = base.gas_series_reach;
    CAPTURE(gamma, reach);
    REQUIRE(reach > 1e-3);  // wider than a split step's change of R in the seed
    REQUIRE(reach <= 0.5);
    double worst = 0.0;
    for (const double R_ref : {5e-6, 3.7e-5, 1e-3}) {
      const IkwParticleSystem s = base.about(R_ref);
      CHECK(s.folded_gas_pressure(R_ref) == s.power_gas_pressure(R_ref));  // u = 0: the power's
      for (int j = -200; j <= 200; ++j) {
        const double R = R_ref * (1.0 + reach * j / 200.0);
        const long double u = (static_cast<long double>(R) - R_ref) / R_ref;
        if (std::fabs(static_cast<double>(u)) > reach) continue;  // R's own rounding at the ends
        const long double exact =
            static_cast<long double>(s.gas_ref_p) * powl(1.0L + u, -3.0L * gamma);
        const double e = static_cast<double>(std::fabs(s.folded_gas_pressure(R) / exact - 1.0L));
        worst = std::fmax(worst, e);
      }
      // Beyond the reach, and with no reference, the power itself.
      for (const double R :
           {R_ref * (1.0 + 1.01 * reach), R_ref * (1.0 - 1.01 * reach), 0.5 * R_ref})
        CHECK(s.folded_gas_pressure(R) == s.power_gas_pressure(R));
      CHECK(base.folded_gas_pressure(R_ref * (1.0 + 0.5 * reach)) ==
            base.power_gas_pressure(R_ref * (1.0 + 0.5 * reach)));
      CHECK(std::isnan(s.folded_gas_pressure(NAN)));
    }
    CAPTURE(worst / 0x1p-53);
    CHECK(worst <= 2.1 * 0x1p-53);
  }
  // A radius that is no radius leaves the system without a reference.
  for (const double R : {0.0, -1e-6, double{INFINITY}, double{NAN}})
    CHECK(sys.about(R).gas_ref_reach < 0.0);
}
