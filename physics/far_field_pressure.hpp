#pragma once
// Liquid pressure far from a bubble as a function of time, one formula for every profile that
// the 0D scenes offer (constant, step, ramp, harmonic driving and their sums):
//     p_inf(t) = p_inf + dp * ramp(t) + p_amplitude * sin(2 pi frequency t),
//     ramp(t)  = clamp((t - t_change) / ramp_time, 0, 1)   (a step at t_change if ramp_time = 0).
// Every field has a neutral default, so the right-hand side never switches on a profile kind.
#include <cmath>

#include "physics/host_device.hpp"

namespace bubbly {

struct FarFieldPressure {
  double p_inf = 101325.0;   ///< pressure before the change, Pa
  double dp = 0.0;           ///< pressure change, reached at t_change + ramp_time, Pa
  double t_change = 0.0;     ///< start of the change, s
  double ramp_time = 0.0;    ///< duration of the change, s (0: a step, taken at t >= t_change)
  double p_amplitude = 0.0;  ///< harmonic driving amplitude, Pa
  double frequency = 0.0;    ///< harmonic driving frequency, Hz
};

namespace detail {
constexpr double two_pi = 6.283185307179586476925286766559;
}

/// Fraction of dp applied at time t (0 before, 1 after the change).
BUBBLY_HD inline double far_field_ramp(const FarFieldPressure& f, double t) {
  if (f.ramp_time > 0.0) {
    const double s = (t - f.t_change) / f.ramp_time;
    return s <= 0.0 ? 0.0 : (s >= 1.0 ? 1.0 : s);
  }
  return t >= f.t_change ? 1.0 : 0.0;
}

/// p_inf(t), Pa.
BUBBLY_HD inline double far_field_pressure(const FarFieldPressure& f, double t) {
  double p = f.p_inf + f.dp * far_field_ramp(f, t);
  // The test skips a sine per RHS evaluation for undriven bubbles; it is not a profile switch.
  if (f.p_amplitude != 0.0) p += f.p_amplitude * std::sin(detail::two_pi * f.frequency * t);
  return p;
}

/// dp_inf/dt, Pa/s (a step contributes nothing: integrators see it as a discontinuity, which
/// the error control resolves by rejecting the steps across it).
BUBBLY_HD inline double far_field_pressure_rate(const FarFieldPressure& f, double t) {
  double r = 0.0;
  if (f.ramp_time > 0.0 && t > f.t_change && t < f.t_change + f.ramp_time) r = f.dp / f.ramp_time;
  if (f.p_amplitude != 0.0) {
    const double w = detail::two_pi * f.frequency;
    r += f.p_amplitude * w * std::cos(w * t);
  }
  return r;
}

}  // namespace bubbly
