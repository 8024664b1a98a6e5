#pragma once
// The step loop that every adaptive one-step method shares: clip to t1, reject and retry,
// decide when a system has failed. A method supplies a stepper with
//   begin(sys, t, y, st)        once per call, before the first step (e.g. the FSAL stage)
//   start(sys, t, y, st)        once per new accepted state (e.g. the Jacobian)
//   attempt(sys, t, y, h, ynew, tol, st) -> Attempt   one trial step of size h
//   accept()                    the trial became the new state
//   grow(h, err, after_reject) / shrink(h, err)       step-size controller
//   f0()                        f(t0, y0), for the starting-step estimate
// Host and device code.
#include "solvers/ode.hpp"

namespace bubbly::ode::detail {

struct Attempt {
  Status status;  ///< ok, or why the trial state is unusable (not_admissible, ...)
  double err;     ///< scaled error norm; <= 1 passes
};

template <class Stepper, OdeSystem S>
BUBBLY_HD Outcome adaptive_integrate(Stepper& stepper, const S& sys, double t0, double t1,
                                     double* y, double& h, const Tolerances<S::size>& tol,
                                     const StepControl& ctl, Stats& st) {
  constexpr int N = S::size;
  if (!(t1 >= t0) || !std::isfinite(t0) || !std::isfinite(t1) || !sys.admissible(y))
    return {Status::invalid_input, t0};
  if (t1 == t0) return {Status::ok, t1};
  const double h_max = ctl.h_max > 0.0 ? min(ctl.h_max, t1 - t0) : t1 - t0;
  stepper.begin(sys, t0, y, st);
  if (!(h > 0.0) || !std::isfinite(h))
    h = initial_step(sys, t0, y, stepper.f0(), Stepper::local_order, tol, h_max, st);
  h = min(h, h_max);

  double t = t0;
  long attempts = 0;
  bool after_reject = false, new_state = true;
  // Reported when the step size falls below the minimum: the cause of the last rejection.
  Status reason = Status::step_size_underflow;
  double ynew[N];
  for (;;) {
    if (attempts >= ctl.max_steps) return {Status::too_many_steps, t};
    if (!(h >= min_step(ctl, t, t1))) return {reason, t};
    // Stretching by up to 1% avoids a sliver of a last step (Hairer's DOPRI5 does the same).
    const bool last = t + 1.01 * h >= t1;
    const double hs = last ? t1 - t : h;
    if (new_state) {
      stepper.start(sys, t, y, st);
      new_state = false;
    }
    ++attempts;
    const Attempt a = stepper.attempt(sys, t, y, hs, ynew, tol, st);
    if (a.status == Status::ok && a.err <= 1.0) {
      ++st.steps;
      stepper.accept();
      for (int k = 0; k < N; ++k) y[k] = ynew[k];
      const double h_next = stepper.grow(hs, a.err, after_reject);
      after_reject = false;
      new_state = true;
      if (last) {
        // A step clipped to t1 says little about the step the solution allows: keep the
        // proposal made before the clip unless the controller now asks for less than hs.
        h = h_next >= hs ? max(h_next, h) : h_next;
        return {Status::ok, t1};
      }
      t += hs;
      h = min(h_next, h_max);
    } else {
      ++st.rejected;
      after_reject = true;
      if (a.status == Status::ok) {
        reason = Status::step_size_underflow;
        h = stepper.shrink(hs, a.err);
      } else {
        reason = a.status;
        h = 0.25 * hs;
      }
    }
  }
}

/// Equal steps of at most ctl.fixed_step without error control (order tests), with the same
/// stepper: a step that gives an inadmissible or non-finite state fails the system at once.
template <class Stepper, OdeSystem S>
BUBBLY_HD Outcome fixed_step_integrate(Stepper& stepper, const S& sys, double t0, double t1,
                                       double* y, const Tolerances<S::size>& tol,
                                       const StepControl& ctl, Stats& st) {
  constexpr int N = S::size;
  if (!(t1 >= t0) || !sys.admissible(y)) return {Status::invalid_input, t0};
  if (t1 == t0) return {Status::ok, t1};
  const long n = fixed_step_count(t0, t1, ctl.fixed_step);
  if (n > ctl.max_steps) return {Status::too_many_steps, t0};
  const double hs = (t1 - t0) / static_cast<double>(n);
  stepper.estimate_error = false;
  stepper.begin(sys, t0, y, st);
  double ynew[N];
  for (long i = 0; i < n; ++i) {
    const double t = t0 + static_cast<double>(i) * hs;
    stepper.start(sys, t, y, st);
    const Attempt a = stepper.attempt(sys, t, y, hs, ynew, tol, st);
    if (a.status != Status::ok) return {a.status, t};
    stepper.accept();
    for (int k = 0; k < N; ++k) y[k] = ynew[k];
    ++st.steps;
  }
  return {Status::ok, t1};
}

}  // namespace bubbly::ode::detail
