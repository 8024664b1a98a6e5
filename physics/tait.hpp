#pragma once
// Tait equation of state for the liquid phase with its own reference state (model.md §2,
// seed eq. 4):  p = p_ref + B [ (rho_l / rho0)^n - 1 ],  B = rho0 c0^2 / n.
// The reference state (p_ref, rho0, c0) stays that of the liquid whatever a scene's initial
// pressure is, so that a layer held at 150 atm is compressed liquid (rho_l1 = 1006.58 kg/m^3).
#include <cmath>

#include "physics/host_device.hpp"

namespace bubbly {

struct TaitParams {
  double p_ref = 101325.0;  ///< reference pressure, Pa
  double rho0 = 1000.0;     ///< liquid density at p_ref, kg/m^3
  double c0 = 1500.0;       ///< liquid sound speed at p_ref, m/s
  double n = 7.0;           ///< Tait exponent
};

/// Derived constants, computed once on the host.
struct Tait {
  double p_ref, rho0, c0, n, B;
  int n_integer;  ///< n when n is a small integer (fast power), else -1

  static Tait from(const TaitParams& q) {
    const double r = std::round(q.n);
    const int ni = (r == q.n && r >= 1 && r <= 16) ? static_cast<int>(r) : -1;
    return {q.p_ref, q.rho0, q.c0, q.n, q.rho0 * q.c0 * q.c0 / q.n, ni};
  }
};

/// ratio^k for a small non-negative integer k, by repeated squaring.
BUBBLY_HD inline double integer_power(double ratio, int k) {
  // Water's exponent 7 and the 6 of its sound speed and slope, without the loop: on the device
  // each round of it is a branch on the path of every bubble stage, closure and ring rate. The
  // same products in the loop's order (1 r = r exactly), so the same bits.
  if (k == 7) {
    const double r2 = ratio * ratio, r4 = r2 * r2;
    return ratio * r2 * r4;
  }
  if (k == 6) {
    const double r2 = ratio * ratio;
    return r2 * (r2 * r2);
  }
  double r = 1.0;
  while (k > 0) {
    if (k & 1) r *= ratio;
    ratio *= ratio;
    k >>= 1;
  }
  return r;
}

/// (rho_l/rho0)^(n - extra). The pressure is evaluated per particle per stage, and std::pow
/// costs more than the rest of the equation of state together: integer n takes squarings.
BUBBLY_HD inline double tait_ratio_power(const Tait& t, double ratio, int extra = 0) {
  if (t.n_integer > extra) return integer_power(ratio, t.n_integer - extra);
  return std::pow(ratio, t.n - extra);
}

/// Liquid pressure p(rho_l), Pa.
BUBBLY_HD inline double tait_pressure(const Tait& t, double rho_l) {
  return t.p_ref + t.B * (tait_ratio_power(t, normal_quotient(rho_l, t.rho0)) - 1.0);
}

/// Liquid sound speed c_l = sqrt(dp/drho_l) = c0 (rho_l/rho0)^((n-1)/2), m/s.
BUBBLY_HD inline double tait_sound_speed(const Tait& t, double rho_l) {
  return t.c0 * std::sqrt(tait_ratio_power(t, normal_quotient(rho_l, t.rho0), 1));
}

/// Pressure and sound speed together, sharing the one power: p = p_ref + B (r^n - 1),
/// c = c0 sqrt(r^(n-1)), r = rho_l/rho0.
struct TaitState {
  double p, c;
};

/// The same with the exponent a compile-time integer N (N > 0): loops over particles then
/// vectorise. N = 0 takes t.n at run time.
template <int N>
BUBBLY_HD inline TaitState tait_state_fixed(const Tait& t, double rho_l) {
  const double ratio = normal_quotient(rho_l, t.rho0);  // a liquid's density, normal
  double r_n1 = 1.0;
  if constexpr (N > 0) {
    for (int k = 0; k < N - 1; ++k) r_n1 *= ratio;
  } else {
    r_n1 = tait_ratio_power(t, ratio, 1);
  }
  return {t.p_ref + t.B * (r_n1 * ratio - 1.0), t.c0 * std::sqrt(r_n1)};
}

BUBBLY_HD inline TaitState tait_state(const Tait& t, double rho_l) {
  return tait_state_fixed<0>(t, rho_l);
}

/// Inverse of tait_pressure: the liquid density at pressure p, kg/m^3.
BUBBLY_HD inline double tait_density(const Tait& t, double p) {
  return t.rho0 * std::pow(1.0 + (p - t.p_ref) / t.B, 1.0 / t.n);
}

/// The liquid at pressure p: its density and the square of its sound speed. With
/// X = 1 + (p - p_ref)/B, rho_l = rho0 X^(1/n) and c_l^2 = c0^2 (rho_l/rho0)^(n-1) = c0^2 X /
/// X^(1/n): one log and one exp, where tait_density and tait_sound_speed take a pow, a power and a
/// sqrt (an equilibrium iteration asks for both at every step of its Newton iteration).
struct TaitLiquid {
  double rho_l, c2;
};

BUBBLY_HD inline TaitLiquid tait_liquid_at_pressure(const Tait& t, double p) {
  const double X = 1.0 + (p - t.p_ref) / t.B;
  const double root = std::exp(std::log(X) / t.n);
  return {t.rho0 * root, t.c0 * t.c0 * X / root};
}

/// Specific elastic energy of the liquid relative to a constant outside pressure p_out:
/// e(rho) = integral of (p(rho') - p_out) / rho'^2 d rho' from rho0 to rho, J/kg (closed form
/// of the Tait law). With p_out = p_ambient, the sum of m e over particles plus the kinetic
/// energy is what a layer under ambient pressure conserves, less viscous dissipation.
BUBBLY_HD inline double tait_specific_energy(const Tait& t, double rho, double p_out) {
  const double a = t.p_ref - t.B - p_out;  // p = a + p_out + B (rho/rho0)^n
  auto prim = [&](double r) {
    return (-a + t.B * tait_ratio_power(t, r / t.rho0) / (t.n - 1.0)) / r;
  };
  return prim(rho) - prim(t.rho0);
}

}  // namespace bubbly
