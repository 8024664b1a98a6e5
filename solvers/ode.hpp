#pragma once
// What every per-system integrator shares: the ODE system concept, tolerances, step controls,
// outcomes and counters. Host and device code: no exceptions, no allocation, no virtual calls.
//
// An ODE system is a small struct (one per particle, with its own frozen parameters):
//
//   struct MySystem {
//     static constexpr int size = 2;                                    // state size N
//     BUBBLY_HD void rhs(double t, const double* y, double* dydt) const;  // f(t, y)
//     BUBBLY_HD void jacobian(double t, const double* y, double* J) const;  // df/dy, row-major
//     BUBBLY_HD bool admissible(const double* y) const;                  // e.g. R > 0, finite
//     // optional, for non-autonomous systems used with Rosenbrock methods:
//     BUBBLY_HD void time_derivative(double t, const double* y, double* dfdt) const;
//   };
//
// A system without time_derivative is taken as autonomous by the Rosenbrock method.
#include <cmath>
#include <concepts>

#include "physics/host_device.hpp"

namespace bubbly::ode {

template <class S>
concept OdeSystem = requires(const S& s, double t, const double* y, double* out) {
  requires S::size >= 1;
  s.rhs(t, y, out);
  s.jacobian(t, y, out);
  { s.admissible(y) } -> std::convertible_to<bool>;
};

template <class S>
concept HasTimeDerivative = requires(const S& s, double t, const double* y, double* out) {
  s.time_derivative(t, y, out);
};

/// Why a system stopped before t1. ok is 0, so a status array can be tested with any().
enum class Status : int {
  ok = 0,
  step_size_underflow,  ///< the error test kept failing down to the minimum step
  not_admissible,       ///< steps down to the minimum all gave a state the system refuses
  not_finite,           ///< steps down to the minimum all gave a non-finite value
  singular_matrix,      ///< the implicit method's matrix stayed singular down to the minimum step
  too_many_steps,       ///< StepControl::max_steps step attempts before t1
  convergence_failure,  ///< CVODE: the nonlinear solver kept failing
  invalid_input,        ///< t1 < t0, an inadmissible initial state, or no usable step size
  solver_error,         ///< CVODE reported another error (see the failure's detail)
};

BUBBLY_HD inline const char* status_text(Status s) {
  switch (s) {
    case Status::ok:
      return "ok";
    case Status::step_size_underflow:
      return "step size below the minimum (error test failures)";
    case Status::not_admissible:
      return "state not admissible (e.g. R <= 0) at every step size";
    case Status::not_finite:
      return "non-finite state at every step size";
    case Status::singular_matrix:
      return "singular iteration matrix at every step size";
    case Status::too_many_steps:
      return "too many steps";
    case Status::convergence_failure:
      return "nonlinear solver convergence failures";
    case Status::invalid_input:
      return "invalid input (interval, initial state or step size)";
    case Status::solver_error:
      return "solver error";
  }
  return "unknown status";
}

/// Error weights: component k of the local error is measured against atol[k] + rtol |y_k|.
/// atol carries the component's unit (R in metres, R' in m/s).
template <int N>
struct Tolerances {
  double rtol = 1e-6;
  double atol[N];
};

struct StepControl {
  double h_min = 0.0;       ///< smallest step, s, before a system is flagged (0: round-off)
  double h_max = 0.0;       ///< largest step, s (0: t1 - t0)
  long max_steps = 500000;  ///< step attempts per system per call
  double fixed_step = 0.0;  ///< > 0: equal steps of at most this size, no error control
};

/// Counters, summed over a batch. Printed like SUNDIALS' final statistics (solvers/batch.hpp).
struct Stats {
  long steps = 0;              ///< accepted steps
  long rejected = 0;           ///< rejected attempts (error test, inadmissible state, singular
                               ///< matrix; CVODE: error-test plus convergence failures)
  long rhs_evals = 0;          ///< right-hand side evaluations
  long jac_evals = 0;          ///< Jacobian evaluations
  long lu_decompositions = 0;  ///< LU factorisations of the iteration matrix
  long newton_iterations = 0;  ///< nonlinear iterations (CVODE only)
  long failures = 0;           ///< systems flagged failed

  BUBBLY_HD Stats& operator+=(const Stats& o) {
    steps += o.steps;
    rejected += o.rejected;
    rhs_evals += o.rhs_evals;
    jac_evals += o.jac_evals;
    lu_decompositions += o.lu_decompositions;
    newton_iterations += o.newton_iterations;
    failures += o.failures;
    return *this;
  }
};

/// How one system's integration ended: its status and the time it reached (t1 when ok; for a
/// failure the state is left at that time, the last accepted one).
struct Outcome {
  Status status;
  double t;
};

namespace detail {

constexpr double epsilon = 2.220446049250313e-16;

BUBBLY_HD inline double min(double a, double b) { return a < b ? a : b; }
BUBBLY_HD inline double max(double a, double b) { return a > b ? a : b; }

template <int N>
BUBBLY_HD bool all_finite(const double* y) {
  bool finite = true;  // no early return: a branch per component on the device's stage path
  for (int k = 0; k < N; ++k) finite &= static_cast<bool>(std::isfinite(y[k]));
  return finite;
}

/// Root mean square of err_k / (atol_k + rtol max(|y0_k|, |y1_k|)) (Hairer, Norsett & Wanner,
/// Solving ODEs I, 2nd ed., II.4 eq. 4.11).
template <int N>
BUBBLY_HD double error_norm(const double* err, const double* y0, const double* y1,
                            const Tolerances<N>& tol) {
  double s = 0.0;
  for (int k = 0; k < N; ++k) {
    const double sc = tol.atol[k] + tol.rtol * max(std::fabs(y0[k]), std::fabs(y1[k]));
    // err_k is 0 or of the order of a step's error, sc >= atol_k > 0: normal_quotient's range.
    const double e = normal_quotient(err[k], sc);
    s += e * e;
  }
  return std::sqrt(s / N);
}

template <OdeSystem S>
BUBBLY_HD void time_derivative(const S& s, double t, const double* y, double* ft) {
  if constexpr (HasTimeDerivative<S>) {
    s.time_derivative(t, y, ft);
  } else {
    for (int k = 0; k < S::size; ++k) ft[k] = 0.0;
  }
}

/// The smallest step allowed on [t0, t1] at time t: the user's h_min, or where steps no longer
/// change t by more than a few units of round-off (16 eps max(|t|, |t1|), never zero).
BUBBLY_HD inline double min_step(const StepControl& c, double t, double t1) {
  const double a = std::fabs(t) > std::fabs(t1) ? std::fabs(t) : std::fabs(t1);
  return max(max(c.h_min, 16.0 * epsilon * a), 1e-300);
}

/// Starting step (Hairer, Norsett & Wanner, Solving ODEs I, II.4, "Starting step size"; their
/// HINIT), for a local error estimate of order local_order in h (5 for DOPRI5, 4 for RODAS4).
/// Costs one extra RHS evaluation.
template <OdeSystem S>
BUBBLY_HD double initial_step(const S& s, double t0, const double* y0, const double* f0,
                              int local_order, const Tolerances<S::size>& tol, double h_max,
                              Stats& st) {
  constexpr int N = S::size;
  double dnf = 0.0, dny = 0.0;
  for (int k = 0; k < N; ++k) {
    const double sk = tol.atol[k] + tol.rtol * std::fabs(y0[k]);
    dnf += (f0[k] / sk) * (f0[k] / sk);
    dny += (y0[k] / sk) * (y0[k] / sk);
  }
  double h = (dnf <= 1e-10 || dny <= 1e-10) ? 1e-6 * h_max : 0.01 * std::sqrt(dny / dnf);
  h = min(h, h_max);
  double y1[N], f1[N];
  for (int tries = 0; tries < 40; ++tries) {
    for (int k = 0; k < N; ++k) y1[k] = y0[k] + h * f0[k];
    if (s.admissible(y1)) break;
    h *= 0.1;
  }
  s.rhs(t0 + h, y1, f1);
  ++st.rhs_evals;
  double der2 = 0.0;
  for (int k = 0; k < N; ++k) {
    const double sk = tol.atol[k] + tol.rtol * std::fabs(y0[k]);
    der2 += ((f1[k] - f0[k]) / sk) * ((f1[k] - f0[k]) / sk);
  }
  der2 = std::sqrt(der2) / h;
  const double der12 = max(std::fabs(der2), std::sqrt(dnf));
  const double h1 = (der12 <= 1e-15 || !std::isfinite(der12))
                        ? max(1e-6 * h_max, h * 1e-3)
                        : std::pow(0.01 / der12, 1.0 / local_order);
  return min(min(100.0 * h, h1), h_max);
}

/// Number of equal steps of at most h that cover [t0, t1] (at least one). An interval that
/// exceeds a multiple of h by 1e-9 relative counts as that multiple: t1 - t0 carries the
/// round-off of t0 and t1 (e.g. t0 = (j - 1) h, t1 = j h for large j).
BUBBLY_HD inline long fixed_step_count(double t0, double t1, double h) {
  const double n = std::ceil((t1 - t0) / h * (1.0 - 1e-9));
  return n < 1.0 ? 1 : static_cast<long>(n);
}

}  // namespace detail
}  // namespace bubbly::ode
