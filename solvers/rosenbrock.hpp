#pragma once
// RODAS4: an L-stable, stiffly accurate Rosenbrock method of order 4 with an embedded order-3
// error estimate, six stages, one Jacobian and one LU factorisation per step (E. Hairer and
// G. Wanner, Solving ODEs II, 2nd ed., section IV.7; the coefficients of their code rodas.f,
// METH = 1, in its transformed form:
//     (I/(h gamma) - J) u_i = f(t + alpha_i h, y + sum_j a_ij u_j) + sum_j (c_ij/h) u_j
//                              + gamma_i h df/dt,
//     y_new = y + sum_j a_6j u_j + u_6 (stiffly accurate), error = u_6).
// The step-size controller is rodas.f's, with Gustafsson's predictive correction. The
// Jacobian is the system's analytic one, evaluated once per accepted state and reused after a
// rejection. The right-hand side is only evaluated at admissible states. Host and device code.
#include "solvers/adaptive.hpp"
#include "solvers/ode.hpp"
#include "solvers/small_lu.hpp"

namespace bubbly::ode {

namespace detail {

template <int N>
struct Rodas4Stepper {
  static constexpr int local_order = 4;
  static constexpr double gamma = 0.25;
  static constexpr double c2 = 0.386, c3 = 0.21, c4 = 0.63;
  static constexpr double d1 = 0.25, d2 = -0.1043, d3 = 0.1035, d4 = -0.3620000000000023e-01;
  static constexpr double a21 = 0.1544000000000000e+01;
  static constexpr double a31 = 0.9466785280815826e+00, a32 = 0.2557011698983284e+00;
  static constexpr double a41 = 0.3314825187068521e+01, a42 = 0.2896124015972201e+01,
                          a43 = 0.9986419139977817e+00;
  static constexpr double a51 = 0.1221224509226641e+01, a52 = 0.6019134481288629e+01,
                          a53 = 0.1253708332932087e+02, a54 = -0.6878860361058950e+00;
  static constexpr double c21 = -0.5668800000000000e+01;
  static constexpr double c31 = -0.2430093356833875e+01, c32 = -0.2063599157091915e+00;
  static constexpr double c41 = -0.1073529058151375e+00, c42 = -0.9594562251023355e+01,
                          c43 = -0.2047028614809616e+02;
  static constexpr double c51 = 0.7496443313967647e+01, c52 = -0.1024680431464352e+02,
                          c53 = -0.3399990352819905e+02, c54 = 0.1170890893206160e+02;
  static constexpr double c61 = 0.8083246795921522e+01, c62 = -0.7981132988064893e+01,
                          c63 = -0.3152159432874371e+02, c64 = 0.1631930543123136e+02,
                          c65 = -0.6058818238834054e+01;
  // rodas.f: 0.2 <= h_new/h <= 6, safety 0.9.
  static constexpr double fac_min = 0.2, fac_max = 6.0, safe = 0.9;

  double f[N], ft[N], J[N * N];
  double h_acc = 0.0, err_acc = 0.0;  // last accepted step and its error (Gustafsson)
  bool has_previous = false;
  bool f_current = false;      // f holds f(t, y) of the current state
  bool estimate_error = true;  // off in fixed-step mode

  BUBBLY_HD const double* f0() const { return f; }

  template <class S>
  BUBBLY_HD void begin(const S& sys, double t, const double* y, Stats& st) {
    sys.rhs(t, y, f);
    ++st.rhs_evals;
    f_current = true;
  }

  template <class S>
  BUBBLY_HD void start(const S& sys, double t, const double* y, Stats& st) {
    if (!f_current) {
      sys.rhs(t, y, f);
      ++st.rhs_evals;
      f_current = true;
    }
    sys.jacobian(t, y, J);
    ++st.jac_evals;
    time_derivative(sys, t, y, ft);
  }

  template <class S>
  BUBBLY_HD static Status stage(const S& sys, double t, const double* yt, double* out, Stats& st) {
    if (!all_finite<N>(yt)) return Status::not_finite;
    if (!sys.admissible(yt)) return Status::not_admissible;
    sys.rhs(t, yt, out);
    ++st.rhs_evals;
    return Status::ok;
  }

  template <class S>
  BUBBLY_HD Attempt attempt(const S& sys, double t, const double* y, double h, double* ynew,
                            const Tolerances<N>& tol, Stats& st) {
    double E[N * N];
    int piv[N];
    const double diag = 1.0 / (h * gamma);
    for (int i = 0; i < N * N; ++i) E[i] = -J[i];
    for (int i = 0; i < N; ++i) E[i * N + i] += diag;
    ++st.lu_decompositions;
    if (!lu_factor<N>(E, piv)) return {Status::singular_matrix, 0.0};

    double u1[N], u2[N], u3[N], u4[N], u5[N], u6[N], yt[N], fs[N];
    const double ih = 1.0 / h;
    Status s;
    for (int k = 0; k < N; ++k) u1[k] = f[k] + h * d1 * ft[k];
    lu_solve<N>(E, piv, u1);

    for (int k = 0; k < N; ++k) yt[k] = y[k] + a21 * u1[k];
    if ((s = stage(sys, t + c2 * h, yt, fs, st)) != Status::ok) return {s, 0.0};
    for (int k = 0; k < N; ++k) u2[k] = fs[k] + ih * c21 * u1[k] + h * d2 * ft[k];
    lu_solve<N>(E, piv, u2);

    for (int k = 0; k < N; ++k) yt[k] = y[k] + a31 * u1[k] + a32 * u2[k];
    if ((s = stage(sys, t + c3 * h, yt, fs, st)) != Status::ok) return {s, 0.0};
    for (int k = 0; k < N; ++k) u3[k] = fs[k] + ih * (c31 * u1[k] + c32 * u2[k]) + h * d3 * ft[k];
    lu_solve<N>(E, piv, u3);

    for (int k = 0; k < N; ++k) yt[k] = y[k] + a41 * u1[k] + a42 * u2[k] + a43 * u3[k];
    if ((s = stage(sys, t + c4 * h, yt, fs, st)) != Status::ok) return {s, 0.0};
    for (int k = 0; k < N; ++k)
      u4[k] = fs[k] + ih * (c41 * u1[k] + c42 * u2[k] + c43 * u3[k]) + h * d4 * ft[k];
    lu_solve<N>(E, piv, u4);

    for (int k = 0; k < N; ++k)
      yt[k] = y[k] + a51 * u1[k] + a52 * u2[k] + a53 * u3[k] + a54 * u4[k];
    if ((s = stage(sys, t + h, yt, fs, st)) != Status::ok) return {s, 0.0};
    for (int k = 0; k < N; ++k)
      u5[k] = fs[k] + ih * (c51 * u1[k] + c52 * u2[k] + c53 * u3[k] + c54 * u4[k]);
    lu_solve<N>(E, piv, u5);

    for (int k = 0; k < N; ++k) yt[k] += u5[k];  // the embedded order-3 solution
    if ((s = stage(sys, t + h, yt, fs, st)) != Status::ok) return {s, 0.0};
    for (int k = 0; k < N; ++k)
      u6[k] = fs[k] + ih * (c61 * u1[k] + c62 * u2[k] + c63 * u3[k] + c64 * u4[k] + c65 * u5[k]);
    lu_solve<N>(E, piv, u6);

    for (int k = 0; k < N; ++k) ynew[k] = yt[k] + u6[k];
    if (!all_finite<N>(ynew)) return {Status::not_finite, 0.0};
    if (!sys.admissible(ynew)) return {Status::not_admissible, 0.0};
    if (!estimate_error) return {Status::ok, 0.0};
    const double err = error_norm<N>(u6, y, ynew, tol);
    if (!std::isfinite(err)) return {Status::not_finite, err};
    return {Status::ok, err};
  }
  BUBBLY_HD void accept() { f_current = false; }

  BUBBLY_HD double grow(double h, double err, bool after_reject) {
    // err^(1/4) by two square roots: no pow in the controller.
    double fac = max(1.0 / fac_max, min(1.0 / fac_min, std::sqrt(std::sqrt(err)) / safe));
    if (has_previous) {
      double gus = (h_acc / h) * std::sqrt(std::sqrt(err * err / err_acc)) / safe;
      gus = max(1.0 / fac_max, min(1.0 / fac_min, gus));
      fac = max(fac, gus);
    }
    has_previous = true;
    h_acc = h;
    err_acc = max(1e-2, err);
    const double h_new = h / fac;
    return after_reject ? min(h_new, h) : h_new;
  }

  BUBBLY_HD double shrink(double h, double err) const {
    return h / max(1.0 / fac_max, min(1.0 / fac_min, std::sqrt(std::sqrt(err)) / safe));
  }
};

}  // namespace detail

struct Rosenbrock {
  static constexpr const char* name = "rosenbrock";
  static constexpr int order = 4;

  /// Integrates y from t0 to t1 with RODAS4. h as for Dopri5::integrate; ctl.fixed_step > 0
  /// takes equal steps without error control (for order tests).
  template <OdeSystem S>
  BUBBLY_HD static Outcome integrate(const S& sys, double t0, double t1, double* y, double& h,
                                     const Tolerances<S::size>& tol, const StepControl& ctl,
                                     Stats& st) {
    detail::Rodas4Stepper<S::size> stepper;
    if (ctl.fixed_step > 0.0)
      return detail::fixed_step_integrate(stepper, sys, t0, t1, y, tol, ctl, st);
    return detail::adaptive_integrate(stepper, sys, t0, t1, y, h, tol, ctl, st);
  }
};

}  // namespace bubbly::ode
