#pragma once
// The laws of the seed's three-stage scheme for the gas concentration K (model.md §3; M. N.
// Davydov, J. Phys.: Conf. Ser. 1359 (2019) 012082). Stage 1 is the full IKW model
// (physics/ikw_particle.hpp); these are the laws of stages 2 and 3 and the pressure of voids.
#include <cmath>

#include "physics/host_device.hpp"
#include "physics/tait.hpp"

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

/// Model (1) with the particle's own gas, the liquid compressible: gas and liquid at one
/// pressure p (model (1)'s premise), the gas polytropic from its initial state (VoidGas) and the
/// liquid on the Tait law, so the mixture's specific volume is
///     1/rho = 1/rho_l(p) + (K0/rho1) (p_g0/p)^(1/gamma)
/// (the mass of the gas neglected, as everywhere in the IKW model) and K = rho (K0/rho1)
/// (p_g0/p)^(1/gamma). Where the gas has expanded (p << p_ref) rho_l(p) is rho0 to 1e-5 and this
/// is the seed's model (1) with p_void = p_g(K). Where the gas is compressed back (a returning
/// layer striking the foam) it stays a mixture that stiffens continuously into the liquid,
/// whereas model (1) with rho_l = rho0 would give a gas pressure growing without bound as
/// rho -> rho0 and then the liquid's p_ref at rho0: a pressure that falls as the density rises,
/// which no step size survives. p is the root of a monotonic function, found by Newton's method
/// in log p safeguarded by bisection, from the guess p_start (the particle's last pressure).
struct FoamState {
  double p;  ///< common pressure of gas and liquid, Pa
  double K;  ///< gas volume fraction
};

BUBBLY_HD inline FoamState foam_equilibrium(const Tait& t, const VoidGas& g, double rho,
                                            double p_start) {
  const double a = g.K0 / g.rho1, inv_gamma = 1.0 / g.gamma, v = 1.0 / rho;
  // f(s) = 1/rho_l(p) + a (p_g0/p)^(1/gamma) - v with s = log p, decreasing in s.
  auto f = [&](double s, double& dfds) {
    const double p = std::exp(s);
    const double rho_l = tait_density(t, p), c_l = tait_sound_speed(t, rho_l);
    const double gas = a * std::pow(g.p_g0 / p, inv_gamma);
    dfds = -p / (rho_l * rho_l * c_l * c_l) - inv_gamma * gas;
    return 1.0 / rho_l + gas - v;
  };
  // The liquid's tension limit p_ref - B < 0 is never reached: p > 0 throughout.
  double lo = std::log(1e-6), hi = std::log(1e12);
  double s = p_start > 1e-6 && p_start < 1e12 ? std::log(p_start) : std::log(g.p_g0);
  for (int k = 0; k < 200; ++k) {
    double d;
    const double fs = f(s, d);
    if (fs > 0.0)
      lo = s;
    else
      hi = s;
    double next = s - fs / d;
    if (!(next > lo && next < hi)) next = 0.5 * (lo + hi);
    if (std::abs(next - s) < 1e-14 || hi - lo < 1e-14) {
      s = next;
      break;
    }
    s = next;
  }
  const double p = std::exp(s);
  return {p, rho * a * std::pow(g.p_g0 / p, inv_gamma)};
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
