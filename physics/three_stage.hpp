#pragma once
// The laws of the seed's three-stage scheme for the gas concentration K (model.md §3; M. N.
// Davydov, J. Phys.: Conf. Ser. 1359 (2019) 012082). Stage 1 is the full IKW model
// (physics/ikw_particle.hpp); these are the laws of stages 2 and 3 and the pressure of voids.
#include <cmath>

#include "physics/host_device.hpp"

namespace bubbly {

/// Stage 2, the seed's model (1): gas and liquid pressures equal, K follows the mixture
/// density, K = 1 - rho/rho_l with rho_l = rho0; K = 0 where the liquid is compressed.
BUBBLY_HD inline double model1_concentration(double rho, double rho0) {
  return rho < rho0 ? 1.0 - rho / rho0 : 0.0;
}

/// The particle's own gas, expanding polytropically from its initial state when K is no longer
/// a bubble fraction: the gas volume per unit mass is K/rho, and p_g (K/rho)^gamma keeps its
/// value p_g0 (K0/rho1)^gamma, the same constant as in stage 1 (there K/rho ~ R^3 and
/// p_g ~ R^(-3 gamma)), so the pressure is continuous at the switch.
struct VoidGas {
  double p_g0;   ///< initial gas pressure, Pa
  double K0;     ///< initial concentration
  double rho1;   ///< initial mixture density, kg/m^3
  double gamma;  ///< polytropic exponent
};

BUBBLY_HD inline double void_gas_pressure(const VoidGas& g, double K, double rho) {
  return g.p_g0 * std::pow(g.K0 * rho / (g.rho1 * K), g.gamma);
}

/// The rate of K of a particle in 1D from its own cell, the stretch of line between its
/// nearest particles: the cell has length (x_hi - x_lo)/2 and a fixed liquid length, and
/// 1 - K is their ratio, so dK/dt = (1 - K) (v_hi - v_lo) / (x_hi - x_lo). Unlike model (1)'s
/// continuity rate it does not vanish when the nearest particle is beyond the kernel's reach:
/// it is the expansion the particle has when it becomes alone, the rate stage 3 keeps.
/// (For the outermost particle, the free end, pass its own position and velocity as hi.)
BUBBLY_HD inline double cell_concentration_rate(double K, double x_lo, double v_lo, double x_hi,
                                                double v_hi) {
  return (1.0 - K) * (v_hi - v_lo) / (x_hi - x_lo);
}

/// Stage 3 laws: after the particle has lost its last neighbour, K grows "by inertia" from K3
/// at the rate `rate` it had then. Both laws have dK/dt = rate at the switch.
///   linear (the seed):   K = K3 + rate t                 (reaches 1 at t = (1 - K3)/rate)
///   hyperbolic:          1 - K = (1 - K3) / (1 + rate t / (1 - K3))
/// The hyperbolic law is the volume of a particle whose neighbours recede at a constant speed
/// (its liquid volume fixed, its volume growing linearly): it approaches 1, never reaches it.
/// The linear law is held at `k_cap` once it gets there, and the caller is told (a particle
/// that is all gas has left the model).
BUBBLY_HD inline double stage3_linear(double K3, double rate, double t, double k_cap) {
  const double K = K3 + rate * t;
  return K < k_cap ? K : k_cap;
}

BUBBLY_HD inline double stage3_hyperbolic(double K3, double rate, double t) {
  const double liquid = 1.0 - K3;
  return 1.0 - liquid / (1.0 + rate * t / liquid);
}

}  // namespace bubbly
