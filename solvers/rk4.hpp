#pragma once
// The classical fourth-order Runge-Kutta method with a fixed step, for order tests and as a
// baseline (Hairer, Norsett & Wanner, Solving ODEs I, II.1, table 1.2, left). Host and device.
#include "solvers/ode.hpp"

namespace bubbly::ode {

struct Rk4 {
  static constexpr const char* name = "rk4";
  static constexpr int order = 4;

  /// Integrates y from t0 to t1 in equal steps of at most ctl.fixed_step (or, if that is 0, of
  /// at most h). No error control: a step that gives an inadmissible or non-finite state fails
  /// the system at once. h is left unchanged.
  template <OdeSystem S>
  BUBBLY_HD static Outcome integrate(const S& sys, double t0, double t1, double* y, double& h,
                                     const Tolerances<S::size>&, const StepControl& ctl,
                                     Stats& st) {
    constexpr int N = S::size;
    const double h_fixed = ctl.fixed_step > 0.0 ? ctl.fixed_step : h;
    if (!(t1 >= t0) || !(h_fixed > 0.0) || !sys.admissible(y)) return {Status::invalid_input, t0};
    if (t1 == t0) return {Status::ok, t1};
    const long n = detail::fixed_step_count(t0, t1, h_fixed);
    if (n > ctl.max_steps) return {Status::too_many_steps, t0};
    const double hs = (t1 - t0) / static_cast<double>(n);
    double k1[N], k2[N], k3[N], k4[N], yt[N];
    for (long i = 0; i < n; ++i) {
      const double t = t0 + static_cast<double>(i) * hs;
      sys.rhs(t, y, k1);
      for (int k = 0; k < N; ++k) yt[k] = y[k] + 0.5 * hs * k1[k];
      sys.rhs(t + 0.5 * hs, yt, k2);
      for (int k = 0; k < N; ++k) yt[k] = y[k] + 0.5 * hs * k2[k];
      sys.rhs(t + 0.5 * hs, yt, k3);
      for (int k = 0; k < N; ++k) yt[k] = y[k] + hs * k3[k];
      sys.rhs(t + hs, yt, k4);
      st.rhs_evals += 4;
      for (int k = 0; k < N; ++k) yt[k] = y[k] + hs / 6.0 * (k1[k] + 2.0 * (k2[k] + k3[k]) + k4[k]);
      if (!detail::all_finite<N>(yt)) return {Status::not_finite, t};
      if (!sys.admissible(yt)) return {Status::not_admissible, t};
      for (int k = 0; k < N; ++k) y[k] = yt[k];
      ++st.steps;
    }
    return {Status::ok, t1};
  }
};

}  // namespace bubbly::ode
