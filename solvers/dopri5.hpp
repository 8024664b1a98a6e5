#pragma once
// Dormand-Prince 5(4) with per-system step control (J. R. Dormand and P. J. Prince, J. Comput.
// Appl. Math. 6 (1980) 19; coefficients, error estimate and the PI step-size controller as in
// Hairer, Norsett & Wanner, Solving ODEs I, 2nd ed., II.5 table 5.2 and their code DOPRI5,
// with beta = 0.04). First-same-as-last: six RHS evaluations per step. The right-hand side is
// only evaluated at admissible states: a stage that is not admissible rejects the step.
// Host and device code.
#include "solvers/adaptive.hpp"
#include "solvers/ode.hpp"

namespace bubbly::ode {

namespace detail {

template <int N>
struct Dopri5Stepper {
  static constexpr int local_order = 5;
  static constexpr double c2 = 1.0 / 5, c3 = 3.0 / 10, c4 = 4.0 / 5, c5 = 8.0 / 9;
  static constexpr double a21 = 1.0 / 5;
  static constexpr double a31 = 3.0 / 40, a32 = 9.0 / 40;
  static constexpr double a41 = 44.0 / 45, a42 = -56.0 / 15, a43 = 32.0 / 9;
  static constexpr double a51 = 19372.0 / 6561, a52 = -25360.0 / 2187, a53 = 64448.0 / 6561,
                          a54 = -212.0 / 729;
  static constexpr double a61 = 9017.0 / 3168, a62 = -355.0 / 33, a63 = 46732.0 / 5247,
                          a64 = 49.0 / 176, a65 = -5103.0 / 18656;
  static constexpr double a71 = 35.0 / 384, a73 = 500.0 / 1113, a74 = 125.0 / 192,
                          a75 = -2187.0 / 6784, a76 = 11.0 / 84;
  static constexpr double e1 = 71.0 / 57600, e3 = -71.0 / 16695, e4 = 71.0 / 1920,
                          e5 = -17253.0 / 339200, e6 = 22.0 / 525, e7 = -1.0 / 40;
  // PI controller of DOPRI5: h_new = h / fac, fac = err^(0.2 - 0.75 beta) / err_old^beta / safe.
  static constexpr double beta = 0.04, expo = 0.2 - 0.75 * beta, safe = 0.9;
  static constexpr double fac_min = 0.2, fac_max = 10.0;  // bounds of h_new / h

  double k1[N], k7[N];
  double log_err_old = -9.210340371976184;  // log(1e-4), Hairer's starting value
  bool estimate_error = true;               // off in fixed-step mode

  BUBBLY_HD const double* f0() const { return k1; }

  template <class S>
  BUBBLY_HD void begin(const S& sys, double t, const double* y, Stats& st) {
    sys.rhs(t, y, k1);
    ++st.rhs_evals;
  }
  template <class S>
  BUBBLY_HD void start(const S&, double, const double*, Stats&) {}

  /// f at a stage state, unless the state is unusable.
  template <class S>
  BUBBLY_HD static Status stage(const S& sys, double t, const double* yt, double* f, Stats& st) {
    if (!all_finite<N>(yt)) return Status::not_finite;
    if (!sys.admissible(yt)) return Status::not_admissible;
    sys.rhs(t, yt, f);
    ++st.rhs_evals;
    return Status::ok;
  }

  template <class S>
  BUBBLY_HD Attempt attempt(const S& sys, double t, const double* y, double h, double* ynew,
                            const Tolerances<N>& tol, Stats& st) {
    double k2[N], k3[N], k4[N], k5[N], k6[N], yt[N];
    Status s;
    for (int k = 0; k < N; ++k) yt[k] = y[k] + h * a21 * k1[k];
    if ((s = stage(sys, t + c2 * h, yt, k2, st)) != Status::ok) return {s, 0.0};
    for (int k = 0; k < N; ++k) yt[k] = y[k] + h * (a31 * k1[k] + a32 * k2[k]);
    if ((s = stage(sys, t + c3 * h, yt, k3, st)) != Status::ok) return {s, 0.0};
    for (int k = 0; k < N; ++k) yt[k] = y[k] + h * (a41 * k1[k] + a42 * k2[k] + a43 * k3[k]);
    if ((s = stage(sys, t + c4 * h, yt, k4, st)) != Status::ok) return {s, 0.0};
    for (int k = 0; k < N; ++k)
      yt[k] = y[k] + h * (a51 * k1[k] + a52 * k2[k] + a53 * k3[k] + a54 * k4[k]);
    if ((s = stage(sys, t + c5 * h, yt, k5, st)) != Status::ok) return {s, 0.0};
    for (int k = 0; k < N; ++k)
      yt[k] = y[k] + h * (a61 * k1[k] + a62 * k2[k] + a63 * k3[k] + a64 * k4[k] + a65 * k5[k]);
    if ((s = stage(sys, t + h, yt, k6, st)) != Status::ok) return {s, 0.0};
    for (int k = 0; k < N; ++k)
      ynew[k] = y[k] + h * (a71 * k1[k] + a73 * k3[k] + a74 * k4[k] + a75 * k5[k] + a76 * k6[k]);
    if ((s = stage(sys, t + h, ynew, k7, st)) != Status::ok) return {s, 0.0};
    if (!estimate_error) return {Status::ok, 0.0};
    double e[N];
    for (int k = 0; k < N; ++k)
      e[k] = h * (e1 * k1[k] + e3 * k3[k] + e4 * k4[k] + e5 * k5[k] + e6 * k6[k] + e7 * k7[k]);
    const double err = error_norm<N>(e, y, ynew, tol);
    if (!std::isfinite(err)) return {Status::not_finite, err};
    return {Status::ok, err};
  }

  BUBBLY_HD void accept() {
    for (int k = 0; k < N; ++k) k1[k] = k7[k];
  }

  BUBBLY_HD double grow(double h, double err, bool after_reject) {
    // One log and one exp instead of two pow calls: the controller runs once per step, and the
    // whole RHS of a bubble costs about as much as a pow.
    const double log_err = std::log(max(err, 1e-300));
    double fac = std::exp(expo * log_err - beta * log_err_old) / safe;
    fac = max(1.0 / fac_max, min(1.0 / fac_min, fac));
    log_err_old = max(log_err, -9.210340371976184);
    const double h_new = h / fac;
    return after_reject ? min(h_new, h) : h_new;
  }

  BUBBLY_HD double shrink(double h, double err) const {
    return h / min(1.0 / fac_min, std::pow(err, expo) / safe);
  }
};

}  // namespace detail

struct Dopri5 {
  static constexpr const char* name = "dopri5";
  static constexpr int order = 5;

  /// Integrates y from t0 to t1. h is the step to try first (<= 0: estimated) and, on return,
  /// the step proposed for the next call. With ctl.fixed_step > 0, takes equal steps of at most
  /// that size without error control (for order tests): a step that gives an inadmissible or
  /// non-finite state then fails the system at once.
  template <OdeSystem S>
  BUBBLY_HD static Outcome integrate(const S& sys, double t0, double t1, double* y, double& h,
                                     const Tolerances<S::size>& tol, const StepControl& ctl,
                                     Stats& st) {
    detail::Dopri5Stepper<S::size> stepper;
    if (ctl.fixed_step > 0.0)
      return detail::fixed_step_integrate(stepper, sys, t0, t1, y, tol, ctl, st);
    return detail::adaptive_integrate(stepper, sys, t0, t1, y, h, tol, ctl, st);
  }
};

}  // namespace bubbly::ode
