#pragma once
// Polytropic gas in a bubble: p_g = p_g0 (R0 / R)^(3 gamma) (model.md §2; the seed prints the
// exponent with R/R0 upside down, which would make the gas pressure rise as the bubble grows).
// gamma = 1 is isothermal, gamma = c_p/c_v adiabatic; the mass of gas is fixed.
#include <cmath>

#include "physics/host_device.hpp"

namespace bubbly {

struct PolytropicGas {
  double p_g0 = 101325.0;  ///< gas pressure at radius R0, Pa
  double R0 = 5e-6;        ///< radius at which the gas pressure is p_g0, m
  double gamma = 1.4;      ///< polytropic exponent
};

/// Gas pressure at radius R, Pa.
BUBBLY_HD inline double polytropic_gas_pressure(const PolytropicGas& g, double R) {
  return g.p_g0 * std::pow(g.R0 / R, 3.0 * g.gamma);
}

/// dp_g/dR at radius R, given p_g = polytropic_gas_pressure(g, R) (saves a second pow).
BUBBLY_HD inline double polytropic_gas_pressure_slope(const PolytropicGas& g, double R,
                                                      double p_g) {
  return normal_quotient(-3.0 * g.gamma * p_g, R);  // both normal for a bubble
}

/// d^2 p_g / dR^2 at radius R, given p_g.
BUBBLY_HD inline double polytropic_gas_pressure_curvature(const PolytropicGas& g, double R,
                                                          double p_g) {
  const double e = 3.0 * g.gamma;
  return e * (e + 1.0) * p_g / (R * R);
}

}  // namespace bubbly
