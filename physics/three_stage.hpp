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
  // exp(log) rather than pow, which on the GPU is a call of its own.
  return g.p_g0 * std::exp(g.gamma * std::log(g.K0 * rho / (g.rho1 * K)));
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
  double p;         ///< common pressure of gas and liquid, Pa
  double K;         ///< gas volume fraction
  int evaluations;  ///< of the function: the closure's cost, which a GPU phase waits for
};

BUBBLY_HD inline FoamState foam_equilibrium(const Tait& t, const VoidGas& g, double rho,
                                            double p_start) {
  const double a = g.K0 / g.rho1, inv_gamma = 1.0 / g.gamma, v = 1.0 / rho;
  const double log_p_g0 = std::log(g.p_g0);
  // The gas's volume per unit mass, a (p_g0/p)^(1/gamma), at s = log p.
  auto gas_volume = [&](double s) { return a * std::exp(inv_gamma * (log_p_g0 - s)); };
  // f(s) = 1/rho_l(p) + a (p_g0/p)^(1/gamma) - v with s = log p, decreasing in s.
  auto f = [&](double s, double& dfds) {
    const double p = std::exp(s);
    const TaitLiquid l = tait_liquid_at_pressure(t, p);
    const double gas = gas_volume(s);
    dfds = -p / (l.rho_l * l.rho_l * l.c2) - inv_gamma * gas;
    return 1.0 / l.rho_l + gas - v;
  };
  // The liquid's tension limit p_ref - B < 0 is never reached: p > 0 throughout.
  double lo = std::log(1e-6), hi = std::log(1e12);
  double s = p_start > 1e-6 && p_start < 1e12 ? std::log(p_start) : std::log(g.p_g0);
  int k = 0;
  double last_newton = 0.0;  // the last step, where it was Newton's (0 at the start, bisected)
  while (k < 200) {
    double d;
    const double fs = f(s, d);
    ++k;
    if (fs > 0.0)
      lo = s;
    else
      hi = s;
    double next = s - fs / d;
    const double step = next - s;
    // A Newton step below the tolerance is the answer, taken before the bracket is checked:
    // such a step may round to s itself, which is an end of the bracket, and bisecting then
    // would throw the converged root away for the middle of what may still be the initial
    // bracket (1e-6 ... 1e12 Pa), a score of iterations to come back.
    if (std::abs(step) < 1e-14) {
      s = next;
      break;
    }
    if (next > lo && next < hi) {
      // Newton's convergence is quadratic: the step after this one would be about
      // c step^2, c = f''/(2 f') estimated by the last two steps as |step| / last^2. Where
      // that is below 1e-15 (under the rounding of s = log p for p above 3 kPa) another
      // evaluation, which would only confirm it, is saved: it is a whole closure's length on
      // the path of a GPU phase that waits for its foam particles.
      const double size = std::abs(step);
      if (last_newton != 0.0 && size < 0.1 * std::abs(last_newton) &&
          size * size * size < 1e-15 * last_newton * last_newton) {
        s = next;
        break;
      }
      last_newton = step;
    } else {
      next = 0.5 * (lo + hi);
      last_newton = 0.0;
    }
    if (std::abs(next - s) < 1e-14 || hi - lo < 1e-14) {
      s = next;
      break;
    }
    s = next;
  }
  return {std::exp(s), rho * gas_volume(s), k};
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

/// Stage 3 by its law from the moment it began (`since` = t - t3).
BUBBLY_HD inline double stage3_concentration(bool hyperbolic, double K3, double rate, double since,
                                             double k_cap) {
  return hyperbolic ? stage3_hyperbolic(K3, rate, since) : stage3_linear(K3, rate, since, k_cap);
}

// --- the scheme per particle: closure, stage changes, the rate of K ------------------------

/// Stages are stored in a double field (all particle fields are doubles); these are their
/// values.
inline constexpr double stage_bubbly = 1.0, stage_foam = 2.0, stage_lone = 3.0;

/// The pressure of stages 2 and 3 (eos.p_void).
enum class VoidPressure { gas, zero, ambient };

/// Everything the closure of the three-stage scheme needs: the rho-frozen bubble system of the
/// medium (any system with at_density(rho), concentration(R), gas_pressure(R) and a Tait
/// liquid `tait`), the void gas and the void pressure.
template <class Medium>
struct ThreeStageLaw {
  Medium medium;
  VoidGas void_gas;
  VoidPressure p_void;
  double p_ambient;

  /// The voids' pressure of a particle whose gas is `content` times its initial amount (a
  /// gas-phase law may have moved gas in or out of its bubbles before they became voids).
  BUBBLY_HD double void_pressure(double K, double rho, double content = 1.0) const {
    switch (p_void) {
      case VoidPressure::gas: {
        VoidGas gas = void_gas;
        gas.K0 *= content;
        return void_gas_pressure(gas, K, rho);
      }
      case VoidPressure::ambient:
        return p_ambient;
      case VoidPressure::zero:
        break;
    }
    return 0.0;
  }
};

/// What the closure gives a particle: K, the pressure of the medium, the signal speed for the
/// step bound, and the gas pressure.
struct ThreeStagePoint {
  double K, p, c, p_gas;
  int evaluations = 0;  ///< of the foam's equation (foam_equilibrium); 0: a closed form
};

/// The closure of one particle of stage `stage` with density rho and bubble radius R (stage 1,
/// R held); p_last is its last pressure (the start of the foam's equilibrium iteration) and
/// K_last its K (stage 3, where K follows its own law); content is its gas over the initial
/// amount (1 unless a gas-phase law moved gas in or out of its bubbles).
template <class Medium>
BUBBLY_HD inline ThreeStagePoint three_stage_point(const ThreeStageLaw<Medium>& law, double stage,
                                                   double rho, double R, double p_last,
                                                   double K_last, double content = 1.0) {
  const Tait& t = law.medium.tait;
  if (stage == stage_bubbly) {
    // The IKW closure with R held (model.md §2): K, rho_l and p algebraic in (rho, R).
    const Medium sys = law.medium.at_density(rho);
    const double K = sys.concentration(R);
    // normal_quotient: the closure's divisions overlap on the device (physics/host_device.hpp).
    const TaitState l = tait_state(t, normal_quotient(rho, 1.0 - K));
    // The frozen sound speed, the fastest signal (model.md §7).
    return {K, l.p, normal_quotient(l.c, 1.0 - K), sys.gas_pressure(R)};
  }
  if (stage == stage_foam && law.p_void == VoidPressure::gas) {
    // Model (1) with the particle's own gas: gas and liquid in equilibrium at one pressure,
    // the liquid compressible, so that a foam struck by the returning layer stiffens into
    // the liquid continuously.
    VoidGas gas = law.void_gas;
    gas.K0 *= content;
    const FoamState f = foam_equilibrium(t, gas, rho, p_last);
    return {f.K, f.p, tait_sound_speed(t, rho / (1.0 - f.K)) / (1.0 - f.K), f.p, f.evaluations};
  }
  const double K = stage == stage_foam ? model1_concentration(rho, t.rho0) : K_last;
  double p, c;
  if (K <= 0.0) {  // model (1) in compression: liquid
    const TaitState l = tait_state(t, rho);
    p = l.p;
    c = l.c;
  } else {
    p = law.void_pressure(K, rho, content);
    // A lone particle carries no signal to anyone: its frozen sound speed, which grows without
    // bound as K -> 1, must not set the step of the whole layer.
    c = stage == stage_lone ? t.c0 : t.c0 / (1.0 - K);
  }
  return {K, p, c, p};  // model (1): gas and liquid pressures equal
}

/// Stage 1 -> 2: taken after a complete step, once K has passed K_switch.
BUBBLY_HD inline bool leaves_bubbles(double stage, double K, double K_switch) {
  return stage == stage_bubbly && K > K_switch;
}

/// Stage 2 -> 3 when the particle has no neighbour left (and has gas), 3 -> 2 when it meets
/// others again; otherwise the stage it has.
BUBBLY_HD inline double neighbour_stage(double stage, int neighbours, double K) {
  if (stage == stage_foam && neighbours == 0 && K > 0.0) return stage_lone;
  if (stage == stage_lone && neighbours > 0) return stage_foam;
  return stage;
}

/// Model (1)'s continuity rate of K, -(d rho/dt)/rho0 where the mixture is expanded.
BUBBLY_HD inline double continuity_concentration_rate(double rho, double drho, double rho0) {
  return rho < rho0 ? -drho / rho0 : 0.0;
}

/// The cell rate of a particle from its nearest particles in position order (the sorted
/// neighbours below and above, if any): below the first is its own mirror image at a wall
/// (else itself), above the last is itself.
BUBBLY_HD inline double cell_rate_between(double K, double x, double v, bool has_lo, double x_lo,
                                          double v_lo, bool has_hi, double x_hi, double v_hi,
                                          bool wall) {
  if (!has_lo) {
    x_lo = wall ? -x : x;
    v_lo = wall ? -v : v;
  }
  if (!has_hi) {
    x_hi = x;
    v_hi = v;
  }
  return x_hi > x_lo ? cell_concentration_rate(K, x_lo, v_lo, x_hi, v_hi) : 0.0;
}

/// The weight of one step of the exponential filter of the rate of K over `window`: exact
/// for piecewise-constant input, so the filtered rate does not depend on the step.
BUBBLY_HD inline double rate_filter_weight(double dt, double window) {
  return 1.0 - std::exp(-dt / window);
}

/// One step of the filter; a particle that has just entered stage 2 starts from its rate.
BUBBLY_HD inline double filtered_rate(double filtered, double rate, double weight, bool first) {
  return first ? rate : filtered + weight * (rate - filtered);
}

}  // namespace bubbly
