#pragma once
// The IKW bubble equation of one SPH particle with its mixture density rho frozen (model.md §2):
// during the bubble substep the particle keeps its mass and volume, so the concentration, the
// liquid density and the liquid pressure are algebraic in R and y = (R, R') is a closed system:
//     K(R)     = K0 rho / (rho_l1 (1 - K0)) (R / R0)^3     (bubbles carried with the liquid)
//     rho_l(R) = rho / (1 - K)
//     p(R)     = tait_pressure(rho_l)                      (seed eq. 4)
//     R''      = ((p_B - p) / rho_l - (3/2) R'^2) / R      (seed eq. 3)
// with p_B = p_g + p_v - 2 sigma/R - 4 mu R'/R, p_g = p_g0 (R0/R)^(3 gamma) and the bubbles in
// equilibrium at t = 0: p_g0 = p_1 + 2 sigma/R0 - p_v. The seed's model is sigma = mu = p_v = 0
// (the defaults); the extra wall terms are the Rayleigh-Plesset ones (physics/bubble_wall.hpp).
// A growing bubble compresses the liquid around it (rho fixed), which makes the system ring at
// omega^2 = omega0^2 + 3 K c_l^2 / R^2, far above the lone bubble's Minnaert frequency.
#include <cmath>
#include <numbers>

#include "physics/bubble_wall.hpp"
#include "physics/host_device.hpp"
#include "physics/polytropic_gas.hpp"
#include "physics/tait.hpp"

namespace bubbly {

/// The medium's initial state: the seed scene's defaults (model.md §5).
struct IkwParams {
  TaitParams liquid{};     ///< liquid equation of state (water, p_ref = 1 atm)
  double p1 = 1.519875e7;  ///< initial pressure, Pa (150 atm)
  double K0 = 1e-4;        ///< initial gas concentration
  double R0 = 5e-6;        ///< initial bubble radius, m
  double gamma = 1.4;      ///< gas polytropic exponent
  BubbleWall wall{};       ///< vapour pressure, surface tension, viscosity: off by default
};

/// Liquid density at the initial pressure, rho_l1 = tait_density(p1), kg/m^3.
inline double ikw_initial_liquid_density(const IkwParams& p) {
  return tait_density(Tait::from(p.liquid), p.p1);
}

/// Initial mixture density rho_l1 (1 - K0), kg/m^3.
inline double ikw_initial_density(const IkwParams& p) {
  return ikw_initial_liquid_density(p) * (1.0 - p.K0);
}

// integer_power() comes from physics/tait.hpp.

struct IkwParticleSystem {
  static constexpr int size = 2;  ///< y = (R, R')

  Tait tait;
  PolytropicGas gas;  ///< p_g0 = p_1 + 2 sigma/R0 - p_v, R0, gamma
  BubbleWall wall;
  double rho;     ///< frozen mixture density, kg/m^3
  double k_coef;  ///< K = k_coef R^3, m^-3
  // The same laws with their constants folded, for the right-hand side (each of the integrators'
  // stages waits for the previous one, so it is the latency of rhs() that counts):
  double inv_rho;       ///< 1 / rho
  double rho_ratio;     ///< rho / rho0, so that rho_l / rho0 = rho_ratio / (1 - K)
  double gas_coef;      ///< p_g0 R0^(3 gamma), so that p_g = gas_coef R^(-3 gamma)
  double gas_exponent;  ///< -3 gamma
  // The gas pressure about a reference radius R_ref (about()): p_g(R) = p_g(R_ref) (1 + u)^a,
  // u = (R - R_ref) / R_ref, a = -3 gamma, by the binomial series where it is exact to
  // rounding. In the seed a bubble's half-step moves R by 5e-6 to 8e-4 of itself after the
  // first 20 us, so every stage of its step takes the series, and only the reference pays a
  // power.
  static constexpr int gas_series_terms = 8;
  double gas_series[gas_series_terms] = {};  ///< binomial coefficients C(a, k), k = 1 ... 8
  double gas_series_reach = 0.0;  ///< |u| within which the series' remainder is below 2^-59
  double gas_ref_R = 0.0;         ///< R_ref
  double gas_ref_inv_R = 0.0;     ///< 1 / R_ref
  double gas_ref_p = 0.0;         ///< p_g(R_ref)
  double gas_ref_reach = -1.0;    ///< gas_series_reach about R_ref; -1 without a reference

  /// The system of a particle of mixture density rho in a medium that started in state p.
  static IkwParticleSystem make(const IkwParams& p, double rho) {
    const Tait t = Tait::from(p.liquid);
    const double rho_l1 = tait_density(t, p.p1);
    const double p_g0 = equilibrium_gas_pressure(p.wall, p.p1, p.R0);
    const double k = p.K0 * rho / (rho_l1 * (1.0 - p.K0) * p.R0 * p.R0 * p.R0);
    IkwParticleSystem s{t,
                        {p_g0, p.R0, p.gamma},
                        p.wall,
                        rho,
                        k,
                        1.0 / rho,
                        rho / t.rho0,
                        p_g0 * std::pow(p.R0, 3.0 * p.gamma),
                        -3.0 * p.gamma};
    s.gas_series_reach = binomial_series(s.gas_exponent, s.gas_series);
    return s;
  }

  /// The coefficients C(a, k), k = 1 ... gas_series_terms, of (1 + u)^a = 1 + sum C(a, k) u^k,
  /// into c; returns the |u| within which the sum's remainder after them is below 2^-59 of
  /// the sum (0 for a non-finite a). The first term left out, |C(a, 9)| |u|^9, is held to 2^-60;
  /// the rest to as much again, since beyond it each term is at most half the one before
  /// (|C(a, k + 1) / C(a, k)| |u| = |a - k| |u| / (k + 1) <= 1/2); and |u| <= 1/2, where
  /// R - R_ref is exact (Sterbenz). For gamma = 1.4 the reach is 5.3e-3.
  static double binomial_series(double a, double* c) {
    constexpr int n = gas_series_terms;
    double term = 1.0;
    for (int k = 1; k <= n; ++k) c[k - 1] = term *= (a - (k - 1)) / k;
    const double next = std::fabs(term * (a - n) / (n + 1));
    if (!std::isfinite(next)) return 0.0;
    // |a - k| / (k + 1) for k > n is largest at k = n + 1 or tends to 1.
    const double ratio = std::fmax(1.0, (std::fabs(a) + n + 1) / (n + 2));
    double reach = std::fmin(0.5, 0.5 / ratio);
    if (next > 0.0) reach = std::fmin(reach, std::pow(0x1p-60 / next, 1.0 / (n + 1)));
    return reach;
  }

  /// The same medium at another frozen density: only the density-dependent constants change
  /// (make() costs two powers; this, none), for a batch rebuilt every step.
  BUBBLY_HD IkwParticleSystem at_density(double rho_new) const {
    IkwParticleSystem s = *this;
    // A density, normal (normal_quotient: the three overlap on the device).
    s.k_coef = k_coef * normal_quotient(rho_new, rho);
    s.rho = rho_new;
    s.inv_rho = normal_reciprocal(rho_new);
    s.rho_ratio = normal_quotient(rho_new, tait.rho0);
    return s;
  }

  BUBBLY_HD double concentration(double R) const { return k_coef * R * R * R; }
  BUBBLY_HD double liquid_density(double R) const { return rho / (1.0 - concentration(R)); }
  BUBBLY_HD double pressure(double R) const { return tait_pressure(tait, liquid_density(R)); }
  BUBBLY_HD double gas_pressure(double R) const { return folded_gas_pressure(R); }

  /// (rho_l/rho0)^n from 1/(1 - K): tait_pressure's power with the folded constants.
  BUBBLY_HD double tait_power(double inv_one_minus_K, int extra) const {
    const double ratio = rho_ratio * inv_one_minus_K;
    return tait.n_integer - extra >= 0 && tait.n_integer > 0
               ? integer_power(ratio, tait.n_integer - extra)
               : std::pow(ratio, tait.n - extra);
  }

  /// The same system with its gas pressure taken about radius R (gas_ref_*): a bubble step
  /// from R builds its system so. One power here; the right-hand sides near R pay none. A
  /// radius that is not positive and finite leaves the system as it is.
  BUBBLY_HD IkwParticleSystem about(double R) const {
    return R > 0.0 && R < INFINITY ? about(R, power_gas_pressure(R)) : *this;
  }
  /// The same about R where p_g(R) is known already: p_g_at_R must be power_gas_pressure(R),
  /// as the closure stores it (gas_pressure() of a system with no reference), so that the
  /// system is about()'s to the bit without its power. A layer keeps p_g at each particle's
  /// radius from its last closure, and a bubble step starts from that radius.
  BUBBLY_HD IkwParticleSystem about(double R, double p_g_at_R) const {
    IkwParticleSystem s = *this;
    if (R > 0.0 && R < INFINITY) {
      s.gas_ref_R = R;
      s.gas_ref_inv_R = normal_reciprocal(R);
      s.gas_ref_p = p_g_at_R;
      s.gas_ref_reach = gas_series_reach;
    }
    return s;
  }

  /// p_g at radius R (polytropic_gas_pressure) with the folded constants: about the reference
  /// by the series where it holds (within gas_ref_reach), else by the power.
  BUBBLY_HD double folded_gas_pressure(double R) const {
    const double series = series_gas_pressure(R);
    if (!series_holds(R)) return power_gas_pressure(R);
    return series;
  }
  /// Whether R is within the series' reach of the reference (none without one).
  BUBBLY_HD bool series_holds(double R) const {
    return std::fabs((R - gas_ref_R) * gas_ref_inv_R) <= gas_ref_reach;
  }
  /// The series about the reference, wherever R is (folded_gas_pressure where it holds).
  BUBBLY_HD double series_gas_pressure(double R) const {
    const double u = (R - gas_ref_R) * gas_ref_inv_R;
    // Estrin's scheme: four products deep where Horner's rule is eight (the stage waits for it).
    // The series is taken before its reach is tested, and the power only where it fails: the
    // series' loads and products then share one stretch of code with the liquid's pressure,
    // which the device's in-order issue runs together, instead of waiting behind the test.
    static_assert(gas_series_terms == 8, "the scheme below sums eight terms");
    const double* c = gas_series;
    const double u2 = u * u, u4 = u2 * u2;
    const double sum = (c[0] + c[1] * u + (c[2] + c[3] * u) * u2) +
                       (c[4] + c[5] * u + (c[6] + c[7] * u) * u2) * u4;
    return gas_ref_p * (1.0 + u * sum);
  }
  /// p_g by the power. exp(log) rather than pow: 8% less time per step in bench ode, 1e-15
  /// relative difference; on the GPU pow is a call of its own (the accurate pow).
  BUBBLY_HD double power_gas_pressure(double R) const {
    return gas_coef * std::exp(gas_exponent * std::log(R));
  }
  struct FoldedGasPressure {
    const IkwParticleSystem* s;
    BUBBLY_HD double operator()(double R) const { return s->folded_gas_pressure(R); }
  };
  struct SeriesGasPressure {
    const IkwParticleSystem* s;
    BUBBLY_HD double operator()(double R) const { return s->series_gas_pressure(R); }
  };
  struct PowerGasPressure {
    const IkwParticleSystem* s;
    BUBBLY_HD double operator()(double R) const { return s->power_gas_pressure(R); }
  };

  /// R'' for the gas pressure gas_pressure_at(R) (the gas laws of physics/gas_law.hpp change
  /// p_g and add to p_B). The gas pressure is asked for after the liquid's, the order in which
  /// rhs() has always evaluated them: the same instructions, the same speed.
  template <class GasPressure>
  BUBBLY_HD double acceleration(double R, double Rdot, const GasPressure& gas_pressure_at) const {
    // R and 1 - K are normal at every admissible state, where alone the right-hand side is
    // taken (normal_reciprocal: the device then overlaps the two).
    const double inv_R = normal_reciprocal(R);
    const double one_minus_K = 1.0 - k_coef * R * R * R;
    const double p = tait.p_ref + tait.B * (tait_power(normal_reciprocal(one_minus_K), 0) - 1.0);
    const double p_g = gas_pressure_at(R);
    const double p_B = p_g + wall.p_v - (2.0 * wall.sigma + 4.0 * wall.mu * Rdot) * inv_R;
    return ((p_B - p) * one_minus_K * inv_rho - 1.5 * Rdot * Rdot) * inv_R;
  }

  BUBBLY_HD void rhs(double, const double* y, double* f) const {
    const double R = y[0], Rdot = y[1];
#if defined(__CUDA_ARCH__)
    // On the device: R'' with the series, one stretch of code with no branch in it (the device
    // overlaps its parts); where the series does not hold, R'' again with the power:
    // folded_gas_pressure's choice, made after the arithmetic rather than in its middle.
    double a = acceleration(R, Rdot, SeriesGasPressure{this});
    if (!series_holds(R)) a = acceleration(R, Rdot, PowerGasPressure{this});
#else
    // On the host the choice in the middle: with a second R'' where the series does not hold,
    // rhs() was no longer inlined into the integrators, and the seed's 2-core runs took 1.39
    // to 1.45 times as long (docs/gpu-tuning-log.md, "The host's right-hand side"). The same
    // bits either way.
    const double a = acceleration(R, Rdot, FoldedGasPressure{this});
#endif
    f[0] = Rdot;
    f[1] = a;
  }

  BUBBLY_HD void jacobian(double, const double* y, double* J) const {
    // The divisions by normal_quotient, the host's division to the bit: at an admissible state
    // R, 1 - K, rho_l and the pressures are normal, and the device, spared the division's
    // range test and slow path, overlaps the independent ones (the layer's ring rate takes
    // this Jacobian for every bubbly particle at every step's end).
    const double R = y[0], Rdot = y[1];
    const double K = concentration(R);
    const double one_minus_K = 1.0 - K;
    const double rho_l = normal_quotient(rho, one_minus_K);
    const double p = tait_pressure(tait, rho_l);
    const double c2 =
        tait.c0 * tait.c0 * tait_power(normal_reciprocal(one_minus_K), 1);  // dp/drho_l
    const double p_g = folded_gas_pressure(R);
    const double p_B = bubble_wall_pressure(wall, p_g, R, Rdot);
    const double A_over_rho_l = normal_quotient(p_B - p, rho_l);
    const double a = normal_quotient(A_over_rho_l - 1.5 * Rdot * Rdot, R);
    // The liquid around a growing bubble is compressed: drho_l/dR = rho_l 3K / (R (1 - K)).
    const double log_slope = normal_quotient(3.0 * K, R * one_minus_K);
    const double dA_dR =
        bubble_wall_pressure_dR(wall, polytropic_gas_pressure_slope(gas, R, p_g), R, Rdot) -
        c2 * rho_l * log_slope;
    J[0] = 0.0;
    J[1] = 1.0;
    J[2] = normal_quotient(normal_quotient(dA_dR, rho_l) - A_over_rho_l * log_slope - a, R);
    J[3] =
        normal_quotient(wall_quotient(bubble_wall_pressure_dRdot(wall, R), rho_l) - 3.0 * Rdot, R);
  }

  BUBBLY_HD bool admissible(const double* y) const {
    // Every test taken (`&`): a stage's one branch waits for them together (solvers/dopri5.hpp).
    return (y[0] > 0.0) & static_cast<bool>(std::isfinite(y[0])) &
           static_cast<bool>(std::isfinite(y[1])) & (concentration(y[0]) < 1.0);
  }
};

/// The fastest rate of a bubble's linearised motion at (R, R'), 1/s: the largest modulus of the
/// eigenvalues of the Jacobian [[0, 1], [J2, J3]] (its ringing frequency, or its growth rate in
/// tension). The split step is bounded by it (docs/stability.md).
template <class System>
BUBBLY_HD double bubble_ring_rate(const System& s, double R, double Rdot) {
  const double y[2] = {R, Rdot};
  double J[4];
  s.jacobian(0.0, y, J);
  const double half = 0.5 * std::fabs(J[3]);
  return half + std::sqrt(half * half + std::fabs(J[2]));
}

namespace detail {
/// Nodes and weights of m-point Gauss-Legendre on [-1, 1] by Newton's method on P_m.
inline void gauss_legendre(int m, double* x, double* w) {
  for (int i = 0; i < m; ++i) {
    double z = std::cos(std::numbers::pi * (i + 0.75) / (m + 0.5));
    double dp = 1.0;
    for (int it = 0; it < 100; ++it) {
      double p0 = 1.0, p1 = z;
      for (int k = 2; k <= m; ++k) {
        const double pk = ((2.0 * k - 1.0) * z * p1 - (k - 1.0) * p0) / k;
        p0 = p1;
        p1 = pk;
      }
      dp = m * (z * p1 - p0) / (z * z - 1.0);
      const double dz = p1 / dp;
      z -= dz;
      if (std::fabs(dz) < 1e-16) break;
    }
    x[i] = z;
    w[i] = 2.0 / ((1.0 - z * z) * dp * dp);
  }
}
}  // namespace detail

/// The energy invariant of the inviscid particle system (model.md §2):
///     E = 1/2 R^3 R'^2 - int_{R0}^{R} r^2 (p_B(r, 0) - p(r)) / rho_l(r) dr,
/// m^5/s^2. dE/dt = R^2 R' (R R'' + 3/2 R'^2 - (p_B - p)/rho_l) = 0 along solutions when mu = 0
/// (viscosity only dissipates it). Composite Gauss-Legendre, exact to round-off for the smooth
/// integrand at radii where the system is admissible. Host only.
inline double ikw_energy(const IkwParticleSystem& s, const double* y) {
  constexpr int m = 10, panels = 48;
  double x[m], w[m];
  detail::gauss_legendre(m, x, w);
  const double a = s.gas.R0, b = y[0];
  const double hp = (b - a) / panels;
  double integral = 0.0;
  for (int j = 0; j < panels; ++j) {
    const double mid = a + (j + 0.5) * hp;
    for (int i = 0; i < m; ++i) {
      const double r = mid + 0.5 * hp * x[i];
      const double p_B = bubble_wall_pressure(s.wall, s.gas_pressure(r), r, 0.0);
      integral += w[i] * 0.5 * hp * r * r * (p_B - s.pressure(r)) / s.liquid_density(r);
    }
  }
  return 0.5 * b * b * b * y[1] * y[1] - integral;
}

}  // namespace bubbly
