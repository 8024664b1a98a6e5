#pragma once
// SPH smoothing kernels, written once for any dimension D. Each kernel is a stateless type with
// a compact support of radius `support * h`; the type is chosen at compile time (no switch in
// the pair loop).
//
// Cubic spline: J. J. Monaghan, Rep. Prog. Phys. 68 (2005) 1703, eq. (2.6) with the
// normalisations 2/3 (1D), 10/(7 pi) (2D), 1/pi (3D).
// Wendland C2: H. Wendland, Adv. Comput. Math. 4 (1995) 389; in 1D psi = (1 - q/2)^3 (1.5 q + 1)
// with norm 5/8, in 2D/3D psi = (1 - q/2)^4 (2 q + 1) with norms 7/(4 pi), 21/(16 pi)
// (Dehnen & Aly, MNRAS 425 (2012) 1068, table 1, rescaled to support 2h).
#include "physics/host_device.hpp"

namespace bubbly {

namespace detail {
constexpr double pi = 3.14159265358979323846;
template <int D>
BUBBLY_HD constexpr double inverse_h_power(double h) {
  return D == 1 ? 1.0 / h : D == 2 ? 1.0 / (h * h) : 1.0 / (h * h * h);
}
}  // namespace detail

template <int D>
struct CubicSpline {
  static constexpr double support = 2.0;  // in units of h
  static constexpr double norm = D == 1 ? 2.0 / 3.0 : D == 2 ? 10.0 / (7.0 * detail::pi) : 1.0 / detail::pi;

  /// The dimensionless shape psi(q), W = norm / h^D psi(r/h).
  BUBBLY_HD static double shape(double q) {
    if (q < 1.0) return 1.0 - 1.5 * q * q + 0.75 * q * q * q;
    if (q < 2.0) {
      const double t = 2.0 - q;
      return 0.25 * t * t * t;
    }
    return 0.0;
  }
  /// d psi / dq, <= 0.
  BUBBLY_HD static double shape_derivative(double q) {
    if (q < 1.0) return -3.0 * q + 2.25 * q * q;
    if (q < 2.0) {
      const double t = 2.0 - q;
      return -0.75 * t * t;
    }
    return 0.0;
  }
  /// W(r, h).
  BUBBLY_HD static double value(double r, double h) {
    return norm * detail::inverse_h_power<D>(h) * shape(r / h);
  }
  /// dW/dr (r, h): the radial derivative, <= 0.
  BUBBLY_HD static double derivative(double r, double h) {
    return norm * detail::inverse_h_power<D>(h) / h * shape_derivative(r / h);
  }
};

template <int D>
struct WendlandC2 {
  static constexpr double support = 2.0;
  static constexpr double norm =
      D == 1 ? 5.0 / 8.0 : D == 2 ? 7.0 / (4.0 * detail::pi) : 21.0 / (16.0 * detail::pi);

  BUBBLY_HD static double shape(double q) {
    if (q >= 2.0) return 0.0;
    const double t = 1.0 - 0.5 * q;
    if constexpr (D == 1) {
      return t * t * t * (1.5 * q + 1.0);
    } else {
      return t * t * t * t * (2.0 * q + 1.0);
    }
  }
  BUBBLY_HD static double shape_derivative(double q) {
    if (q >= 2.0) return 0.0;
    const double t = 1.0 - 0.5 * q;
    if constexpr (D == 1) {
      // d/dq [t^3 (1.5 q + 1)] = -1.5 t^2 (1.5 q + 1) + 1.5 t^3 = -3 q t^2
      return -3.0 * q * t * t;
    } else {
      // d/dq [t^4 (2 q + 1)] = -2 t^3 (2 q + 1) + 2 t^4 = -5 q t^3
      return -5.0 * q * t * t * t;
    }
  }
  BUBBLY_HD static double value(double r, double h) {
    return norm * detail::inverse_h_power<D>(h) * shape(r / h);
  }
  BUBBLY_HD static double derivative(double r, double h) {
    return norm * detail::inverse_h_power<D>(h) / h * shape_derivative(r / h);
  }
};

}  // namespace bubbly
