#pragma once
// Helpers shared by the bubble and ODE tests: running one system through the batch interface
// with outputs, locating turning points, quadrature and log-log fits. Nothing here is checked
// against itself: the references the tests compare with are closed forms computed in the tests.
#include <cmath>
#include <functional>
#include <vector>

#include "physics/ikw_particle.hpp"
#include "solvers/batch.hpp"

namespace bubbly::test {

using ode::Method;
using ode::Stats;
using ode::Status;
using ode::StepControl;
using ode::Tolerances;

/// Samples of a two-state (R, R') trajectory at equally spaced output times.
struct Trajectory {
  std::vector<double> t, R, Rdot, Rddot;
  Stats stats;
  Status status = Status::ok;
};

/// One system integrated from 0 to t_end through the batch interface (a batch of one), with
/// its step size carried from one output interval to the next.
template <class S>
Trajectory run(Method m, const S& sys, double R0, double Rdot0, double t_end, int n_out,
               const Tolerances<2>& tol, const StepControl& ctl = {}) {
  Trajectory tr;
  double y[2] = {R0, Rdot0}, f[2];
  double h = 0.0;
  Status status = Status::ok;
  const ode::BatchArrays a{y, 1, &h, &status};
  auto record = [&](double t) {
    sys.rhs(t, y, f);
    tr.t.push_back(t);
    tr.R.push_back(y[0]);
    tr.Rdot.push_back(y[1]);
    tr.Rddot.push_back(f[1]);
  };
  record(0.0);
  for (int k = 1; k <= n_out; ++k) {
    const double t0 = t_end * (k - 1) / n_out, t1 = t_end * k / n_out;
    const auto r = ode::integrate_batch(
        m, [&](long) { return sys; }, 1, t0, t1, a, tol, ctl);
    tr.stats += r.stats;
    if (!r.ok()) {
      tr.status = status;
      return tr;
    }
    record(t1);
  }
  return tr;
}

/// Cubic Hermite interpolation on [0, 1] of values p0, p1 with derivatives d0, d1 (scaled to
/// the interval).
inline double hermite(double s, double p0, double p1, double d0, double d1) {
  const double s2 = s * s, s3 = s2 * s;
  return (2 * s3 - 3 * s2 + 1) * p0 + (s3 - 2 * s2 + s) * d0 + (-2 * s3 + 3 * s2) * p1 +
         (s3 - s2) * d1;
}

/// A turning point of R: the time where R' crosses zero and R there, from the Hermite cubics
/// of R' (with R'') and R (with R') on the sampling interval.
struct TurningPoint {
  double t, R;
  bool maximum;
};

inline std::vector<TurningPoint> turning_points(const Trajectory& tr) {
  std::vector<TurningPoint> out;
  for (size_t k = 1; k < tr.t.size(); ++k) {
    const double v0 = tr.Rdot[k - 1], v1 = tr.Rdot[k];
    if (!((v0 > 0 && v1 <= 0) || (v0 < 0 && v1 >= 0))) continue;
    const double dt = tr.t[k] - tr.t[k - 1];
    auto v = [&](double s) { return hermite(s, v0, v1, tr.Rddot[k - 1] * dt, tr.Rddot[k] * dt); };
    double lo = 0, hi = 1;
    for (int it = 0; it < 60; ++it) {
      const double mid = 0.5 * (lo + hi);
      ((v(mid) > 0) == (v0 > 0) ? lo : hi) = mid;
    }
    const double s = 0.5 * (lo + hi);
    const double R = hermite(s, tr.R[k - 1], tr.R[k], v0 * dt, v1 * dt);
    out.push_back({tr.t[k - 1] + s * dt, R, v0 > 0});
  }
  return out;
}

/// Mean period between successive maxima of R.
inline double mean_period(const std::vector<TurningPoint>& tp) {
  double first = -1, last = -1;
  int n = 0;
  for (const auto& p : tp) {
    if (!p.maximum) continue;
    if (first < 0) first = p.t;
    last = p.t;
    ++n;
  }
  return n >= 2 ? (last - first) / (n - 1) : NAN;
}

/// Composite Gauss-Legendre (5 points per panel, nodes in closed form) of f over [a, b].
inline double integrate(const std::function<double(double)>& f, double a, double b, int panels) {
  const double x[5] = {0.0, -0.5384693101056831, 0.5384693101056831, -0.9061798459386640,
                       0.9061798459386640};
  const double w[5] = {0.5688888888888889, 0.4786286704993665, 0.4786286704993665,
                       0.2369268850561891, 0.2369268850561891};
  const double hp = (b - a) / panels;
  double s = 0;
  for (int j = 0; j < panels; ++j) {
    const double mid = a + (j + 0.5) * hp;
    for (int i = 0; i < 5; ++i) s += w[i] * f(mid + 0.5 * hp * x[i]);
  }
  return 0.5 * hp * s;
}

/// Least-squares slope of log(y) against log(x).
inline double log_log_slope(const std::vector<double>& x, const std::vector<double>& y) {
  const size_t n = x.size();
  double sx = 0, sy = 0, sxx = 0, sxy = 0;
  for (size_t i = 0; i < n; ++i) {
    const double lx = std::log(x[i]), ly = std::log(y[i]);
    sx += lx;
    sy += ly;
    sxx += lx * lx;
    sxy += lx * ly;
  }
  const double dn = static_cast<double>(n);
  return (dn * sxy - sx * sy) / (dn * sxx - sx * sx);
}

/// Tolerances scaled together: atol_k = rtol * scale_k (the component's typical magnitude), so
/// that rtol alone sets the accuracy asked.
inline Tolerances<2> scaled_tolerances(double rtol, double R_scale, double Rdot_scale) {
  return {rtol, {rtol * R_scale, rtol * Rdot_scale}};
}

/// (R0 + dr)^e - R0^e without cancellation when dr is small.
inline double power_difference(double dr, double R0, double e) {
  return std::pow(R0, e) * std::expm1(e * std::log1p(dr / R0));
}

/// The IKW particle's potential int_{R0}^{R} r^2 (p_g - p)/rho_l dr in closed form, for the
/// seed model (sigma = mu = p_v = 0): with K = a r^3, 1/rho_l = (1 - a r^3)/rho and
/// p = p_ref - B + B (rho/rho0)^n (1 - a r^3)^(-n),
///   int r^2 p_g (1 - a r^3)/rho dr = p_g0 R0^(3g)/rho [r^(3-3g)/(3-3g) - a r^(6-3g)/(6-3g)],
///   int r^2 p (1 - a r^3)/rho dr = (p_ref - B)/rho (r^3/3 - a r^6/6)
///                                  - B (rho/rho0)^n/rho (1 - a r^3)^(2-n) / (3a (2-n)).
/// Each bracket is evaluated as a difference between R and R0 with expm1/log1p, so that the
/// potential keeps its relative accuracy close to R0; the radius is given as R0 + dR.
inline double ikw_closed_form_potential_at(const IkwParticleSystem& s, double dR) {
  const double a = s.k_coef, g = s.gas.gamma, R0 = s.gas.R0, rho = s.rho;
  const Tait& t = s.tait;
  const double gas = s.gas.p_g0 * std::pow(R0, 3 * g) / rho *
                     (power_difference(dR, R0, 3 - 3 * g) / (3 - 3 * g) -
                      a * power_difference(dR, R0, 6 - 3 * g) / (6 - 3 * g));
  const double lin = (t.p_ref - t.B) / rho *
                     (power_difference(dR, R0, 3) / 3 - a * power_difference(dR, R0, 6) / 6);
  const double u0 = 1 - a * R0 * R0 * R0;
  const double du = -a * power_difference(dR, R0, 3);
  const double diff = std::pow(u0, 2 - t.n) * std::expm1((2 - t.n) * std::log1p(du / u0));
  const double stiff = -t.B * std::pow(rho / t.rho0, t.n) / rho * diff / (3 * a * (2 - t.n));
  return gas - (lin + stiff);
}

inline double ikw_closed_form_potential(const IkwParticleSystem& s, double R) {
  return ikw_closed_form_potential_at(s, R - s.gas.R0);
}

/// Largest radius of the particle started at rest at R0: the root of the potential above R0
/// (I > 0 just above R0 when the liquid is in tension).
inline double ikw_max_radius(const IkwParticleSystem& s, double hi = 40e-6) {
  double lo = 1.01 * s.gas.R0;
  for (int i = 0; i < 200; ++i) {
    const double mid = 0.5 * (lo + hi);
    (ikw_closed_form_potential(s, mid) > 0 ? lo : hi) = mid;
  }
  return 0.5 * (lo + hi);
}

/// Period of that ringing, T = 2 int_{R0}^{Rmax} dR / R' with R'^2 = 2 I(R)/R^3; with
/// R = Rc - Rh cos(theta) the inverse square-root end points become smooth.
inline double ikw_period(const IkwParticleSystem& s, double R_max) {
  const double Rc = 0.5 * (s.gas.R0 + R_max), Rh = 0.5 * (R_max - s.gas.R0);
  const double pi = 3.14159265358979323846;
  return 2 * integrate(
                 [&](double th) {
                   const double R = Rc - Rh * std::cos(th);
                   const double I = ikw_closed_form_potential(s, R);
                   return Rh * std::sin(th) / std::sqrt(2 * I / (R * R * R));
                 },
                 0.0, pi, 200);
}

/// Time for the particle started at rest at R0 to first reach R (R0 < R < R_max):
/// t = int_{R0}^{R} dr / sqrt(2 I(r)/r^3); with r = R0 + (R - R0) u^2 the inverse square root
/// at R0 becomes smooth.
inline double ikw_time_to_radius(const IkwParticleSystem& s, double R, int panels = 100) {
  const double R0 = s.gas.R0, d = R - R0;
  return integrate(
      [&](double u) {
        const double dr = d * u * u, r = R0 + dr;
        return 2 * d * u / std::sqrt(2 * ikw_closed_form_potential_at(s, dr) / (r * r * r));
      },
      0.0, 1.0, panels);
}

}  // namespace bubbly::test
