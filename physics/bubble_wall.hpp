#pragma once
// Liquid pressure at the bubble wall (model.md §6; C. E. Brennen, "Cavitation and Bubble
// Dynamics", Oxford 1995, ch. 2): the normal stress balance across a spherical interface with
// surface tension sigma, in a Newtonian liquid of viscosity mu, with vapour at a constant pressure
// p_v beside the gas:
//     p_B = p_g + p_v - 2 sigma / R - 4 mu R' / R.
// The vapour pressure is taken constant (the vapour stays at the saturation pressure of the
// liquid's temperature, which this project does not evolve).
#include <cmath>

#include "physics/host_device.hpp"

namespace bubbly {

struct BubbleWall {
  double p_v = 0.0;    ///< vapour pressure, Pa
  double sigma = 0.0;  ///< surface tension, N/m
  double mu = 0.0;     ///< liquid dynamic viscosity, Pa s
};

/// num / den for a den that is positive and finite, with a zero numerator returned as it
/// stands: +-0 / den is num to the bit, but the device's division leaves its quick path for
/// a zero numerator (a call of its slow path, a few hundred cycles), and the wall's terms are
/// zero wherever sigma and mu are, as in the seed. Any other den is divided as it is.
BUBBLY_HD inline double wall_quotient(double num, double den) {
  return num == 0.0 && den > 0.0 && den < INFINITY ? num : num / den;
}

/// Liquid pressure at the wall p_B, Pa, for gas pressure p_g.
BUBBLY_HD inline double bubble_wall_pressure(const BubbleWall& w, double p_g, double R,
                                             double Rdot) {
  return p_g + w.p_v - wall_quotient(2.0 * w.sigma + 4.0 * w.mu * Rdot, R);
}

/// dp_B/dR at fixed R', for dp_g/dR = dpg_dR.
BUBBLY_HD inline double bubble_wall_pressure_dR(const BubbleWall& w, double dpg_dR, double R,
                                                double Rdot) {
  return dpg_dR + wall_quotient(2.0 * w.sigma + 4.0 * w.mu * Rdot, R * R);
}

/// dp_B/dR' at fixed R.
BUBBLY_HD inline double bubble_wall_pressure_dRdot(const BubbleWall& w, double R) {
  return wall_quotient(-4.0 * w.mu, R);
}

/// Gas pressure that holds a bubble of radius R0 at rest against the liquid pressure p:
/// p_g0 = p + 2 sigma / R0 - p_v (model.md §2: "p_g0 = p_1 (+ 2 sigma/R0)").
BUBBLY_HD inline double equilibrium_gas_pressure(const BubbleWall& w, double p, double R0) {
  return p + 2.0 * w.sigma / R0 - w.p_v;
}

}  // namespace bubbly
