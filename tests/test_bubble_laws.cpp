// The bubble laws themselves: analytic Jacobians and time derivatives against central finite
// differences of the right-hand sides, the far-field pressure profiles against their
// definitions, and the IKW particle's constants and energy invariant against closed forms.
#include <catch2/catch.hpp>
#include <cmath>
#include <vector>

#include "physics/far_field_pressure.hpp"
#include "physics/ikw_particle.hpp"
#include "physics/keller_miksis.hpp"
#include "physics/rayleigh.hpp"
#include "physics/rayleigh_plesset.hpp"
#include "test_ode_support.hpp"

using namespace bubbly;

namespace {

// Each entry of the analytic Jacobian against a central difference of f. Component j is
// perturbed by 1e-6 of its scale sigma_j = max(|y_j|, typical_j) (typical: 1 um, 1 m/s); the
// difference is then accurate to about 1e-8 of the row's scale sum_k |J_ik| sigma_k.
template <class S>
void check_jacobian(const S& s, double t, const double* y) {
  constexpr int N = S::size;
  static_assert(N == 2);
  const double typical[2] = {1e-6, 1.0};
  double J[N * N], fp[N], fm[N], yp[N], ym[N], sigma[N];
  s.jacobian(t, y, J);
  for (int j = 0; j < N; ++j) sigma[j] = std::fmax(std::fabs(y[j]), typical[j]);
  for (int j = 0; j < N; ++j) {
    const double d = 1e-6 * sigma[j];
    for (int k = 0; k < N; ++k) yp[k] = ym[k] = y[k];
    yp[j] += d;
    ym[j] -= d;
    s.rhs(t, yp, fp);
    s.rhs(t, ym, fm);
    for (int i = 0; i < N; ++i) {
      const double fd = (fp[i] - fm[i]) / (2 * d);
      double row = 0;
      for (int k = 0; k < N; ++k) row += std::fabs(J[i * N + k]) * sigma[k];
      INFO("row " << i << " column " << j << " t " << t << " R " << y[0] << " Rdot " << y[1]
                  << " analytic " << J[i * N + j] << " difference " << fd);
      CHECK(std::fabs(J[i * N + j] - fd) * sigma[j] <= 1e-7 * row);
    }
  }
}

template <class S>
void check_time_derivative(const S& s, double t, const double* y, double dt) {
  constexpr int N = S::size;
  double ft[N], fp[N], fm[N];
  s.time_derivative(t, y, ft);
  s.rhs(t + dt, y, fp);
  s.rhs(t - dt, y, fm);
  for (int i = 0; i < N; ++i) {
    const double fd = (fp[i] - fm[i]) / (2 * dt);
    // Round-off of the difference quotient: a few ulps of f over dt.
    CHECK(ft[i] == Approx(fd).epsilon(1e-6).margin(1e-14 * std::fabs(fp[i]) / dt));
  }
}

const std::vector<std::vector<double>> states = {
    {5e-6, 0.0}, {5e-6, 3.0}, {8e-6, -12.0}, {2e-6, 40.0}, {1.5e-5, -0.7}};

}  // namespace

TEST_CASE("far-field pressure: step, ramp and harmonic profiles", "[bubble][laws]") {
  FarFieldPressure step{1e5, 2e5, 1e-6, 0.0, 0.0, 0.0};
  CHECK(far_field_pressure(step, 0.999e-6) == 1e5);
  CHECK(far_field_pressure(step, 1e-6) == 3e5);  // a step is taken at t >= t_change
  CHECK(far_field_pressure_rate(step, 1e-6) == 0.0);

  FarFieldPressure ramp{1e5, 2e5, 1e-6, 2e-6, 0.0, 0.0};
  CHECK(far_field_pressure(ramp, 0.5e-6) == 1e5);
  CHECK(far_field_pressure(ramp, 1.5e-6) == Approx(1e5 + 2e5 * 0.25));
  CHECK(far_field_pressure(ramp, 5e-6) == 3e5);
  CHECK(far_field_pressure_rate(ramp, 1.5e-6) == Approx(2e5 / 2e-6));

  const double pi = 3.14159265358979323846;
  FarFieldPressure driven{1e5, 0.0, 0.0, 0.0, 1.5e5, 2e4};
  const double t = 3.1e-6;
  CHECK(far_field_pressure(driven, t) == Approx(1e5 + 1.5e5 * std::sin(2 * pi * 2e4 * t)));
  CHECK(far_field_pressure_rate(driven, t) ==
        Approx(1.5e5 * 2 * pi * 2e4 * std::cos(2 * pi * 2e4 * t)));
}

TEST_CASE("polytropic gas falls as the bubble grows (misprint corrected)", "[bubble][laws]") {
  const PolytropicGas g{1.5e7, 5e-6, 1.4};
  CHECK(polytropic_gas_pressure(g, 5e-6) == Approx(1.5e7));
  CHECK(polytropic_gas_pressure(g, 1e-5) == Approx(1.5e7 * std::pow(0.5, 4.2)));
  const double R = 7e-6, d = 1e-12, p = polytropic_gas_pressure(g, R);
  const double fd =
      (polytropic_gas_pressure(g, R + d) - polytropic_gas_pressure(g, R - d)) / (2 * d);
  CHECK(polytropic_gas_pressure_slope(g, R, p) == Approx(fd).epsilon(1e-7));
}

TEST_CASE("analytic Jacobians match finite differences", "[bubble][laws]") {
  const PolytropicGas gas{1.2e5, 5e-6, 1.4};
  const FarFieldPressure far{1e5, 3e5, 1e-7, 4e-6, 4e4, 1e5};
  const double t = 1.7e-6;  // inside the ramp, with the harmonic term on

  SECTION("Rayleigh") {
    const RayleighSystem s{gas, 2.3e3, 998.0, far};
    for (const auto& y : states) check_jacobian(s, t, y.data());
    for (const auto& y : states) check_time_derivative(s, t, y.data(), 1e-10);
  }
  SECTION("Rayleigh-Plesset") {
    const RayleighPlessetSystem s{gas, {2.3e3, 0.0728, 0.05}, 998.0, far};
    for (const auto& y : states) check_jacobian(s, t, y.data());
    for (const auto& y : states) check_time_derivative(s, t, y.data(), 1e-10);
  }
  SECTION("Keller-Miksis") {
    const KellerMiksisSystem s{gas, {2.3e3, 0.0728, 0.05}, 998.0, 1480.0, far};
    for (const auto& y : states) check_jacobian(s, t, y.data());
    for (const auto& y : states) check_time_derivative(s, t, y.data(), 1e-10);
  }
  SECTION("IKW particle, seed model and with wall terms") {
    IkwParams p;
    const double rho = 0.99 * ikw_initial_density(p);
    const auto s = IkwParticleSystem::make(p, rho);
    for (const auto& y : states) check_jacobian(s, 0.0, y.data());
    p.wall = {2.3e3, 0.0728, 0.05};
    const auto sw = IkwParticleSystem::make(p, rho);
    for (const auto& y : states) check_jacobian(sw, 0.0, y.data());
  }
}

TEST_CASE("Keller-Miksis tends to Rayleigh-Plesset as c_l grows", "[bubble][laws]") {
  const PolytropicGas gas{1.2e5, 5e-6, 1.4};
  const BubbleWall wall{2.3e3, 0.0728, 0.05};
  const FarFieldPressure far{1e5, 0.0, 0.0, 0.0, 4e4, 1e5};
  const RayleighPlessetSystem rp{gas, wall, 998.0, far};
  const KellerMiksisSystem km{gas, wall, 998.0, 1e12, far};
  for (const auto& y : states) {
    double a[2], b[2];
    rp.rhs(1.3e-6, y.data(), a);
    km.rhs(1.3e-6, y.data(), b);
    CHECK(b[1] == Approx(a[1]).epsilon(1e-8));
  }
}

TEST_CASE("IKW particle: the seed medium's constants (model.md §2, §5)", "[bubble][laws]") {
  const IkwParams p;
  const Tait t = Tait::from(p.liquid);
  const double rho_l1 = ikw_initial_liquid_density(p);
  CHECK(rho_l1 == Approx(1006.58).margin(0.005));
  CHECK(tait_sound_speed(t, rho_l1) == Approx(1529.8).margin(0.05));
  CHECK(t.B == Approx(3.214e8).epsilon(1e-4));

  // At the initial density the bubble is in equilibrium at R0: K = K0, p = p1 = p_g.
  const auto s0 = IkwParticleSystem::make(p, ikw_initial_density(p));
  CHECK(s0.concentration(p.R0) == Approx(p.K0).epsilon(1e-14));
  CHECK(s0.liquid_density(p.R0) == Approx(rho_l1).epsilon(1e-14));
  CHECK(s0.pressure(p.R0) == Approx(p.p1).epsilon(1e-12));
  CHECK(s0.gas_pressure(p.R0) == Approx(p.p1).epsilon(1e-14));
  double y[2] = {p.R0, 0.0}, f[2];
  s0.rhs(0.0, y, f);
  CHECK(std::fabs(f[1]) * p.R0 / rho_l1 < 1e-9 * p.p1 / rho_l1);

  // With surface tension the gas holds the Laplace pressure as well.
  IkwParams ps = p;
  ps.wall.sigma = 0.0728;
  const auto ss = IkwParticleSystem::make(ps, ikw_initial_density(ps));
  CHECK(ss.gas.p_g0 == Approx(p.p1 + 2 * 0.0728 / p.R0));
  ss.rhs(0.0, y, f);
  CHECK(std::fabs(f[1]) * p.R0 < 1e-9 * p.p1 / rho_l1);
}

TEST_CASE("IKW particle: the fast right-hand side evaluates the plain laws", "[bubble][laws]") {
  // rhs() folds constants and evaluates the powers its own way; it must agree with the
  // equations of model.md §2 written with tait_pressure and polytropic_gas_pressure.
  for (const BubbleWall wall : {BubbleWall{}, BubbleWall{2.3e3, 0.0728, 0.05}}) {
    IkwParams p;
    p.wall = wall;
    const auto s = IkwParticleSystem::make(p, 0.99 * ikw_initial_density(p));
    for (const auto& y : states) {
      const double R = y[0], Rdot = y[1];
      const double rho_l = s.rho / (1 - s.k_coef * R * R * R);
      const double p_B =
          polytropic_gas_pressure(s.gas, R) + wall.p_v - (2 * wall.sigma + 4 * wall.mu * Rdot) / R;
      const double a = ((p_B - tait_pressure(s.tait, rho_l)) / rho_l - 1.5 * Rdot * Rdot) / R;
      double f[2];
      s.rhs(0.0, y.data(), f);
      CHECK(f[0] == Rdot);
      // Relative to the size of the terms that cancel in it: the pressures over rho_l R.
      CHECK(std::fabs(f[1] - a) <= 1e-13 * (std::fabs(p_B) + s.tait.B) / (rho_l * R));
    }
  }
}

TEST_CASE("IKW energy invariant: quadrature against the closed-form potential", "[bubble][laws]") {
  const IkwParams p;
  const auto s = IkwParticleSystem::make(p, 0.99 * ikw_initial_density(p));
  // Scale: the work of the gas over the ringing range, 5 to 21 um.
  const double scale = s.gas.p_g0 * p.R0 * p.R0 * p.R0 / s.rho;
  for (double R : {5e-6, 7e-6, 1.2e-5, 2.1e-5, 3.5e-6}) {
    for (double Rdot : {0.0, 13.0}) {
      const double y[2] = {R, Rdot};
      const double E = 0.5 * R * R * R * Rdot * Rdot - test::ikw_closed_form_potential(s, R);
      INFO("R " << R << " Rdot " << Rdot);
      CHECK(std::fabs(ikw_energy(s, y) - E) <= 1e-12 * scale);
    }
  }
}
