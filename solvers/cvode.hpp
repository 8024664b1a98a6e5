#pragma once
// SUNDIALS CVODE (BDF, variable order up to 5, Newton iteration with the dense direct linear
// solver and the system's analytic Jacobian) behind the same per-system call as the other
// integrators, for stiff verification. One CVODE memory serves a whole batch: each system
// starts with CVodeReInit, so it costs no allocation. Host only (SUNDIALS is not called from
// device code); the SUNDIALS headers stay in solvers/cvode.cpp.
//
// CVODE is told a state is unusable through its recoverable-error protocol: the RHS callback
// returns a positive value for an inadmissible state or a non-finite derivative, and CVODE
// retries with a smaller step.
#include <cmath>
#include <memory>
#include <string>

#include "solvers/ode.hpp"

namespace bubbly::ode {

namespace detail {

/// The system behind type-erased callbacks; return 0, or > 0 for a recoverable failure
/// (1: state not admissible, 2: non-finite derivative).
struct CvodeCallbacks {
  int (*rhs)(double t, const double* y, double* f, const void* system);
  void (*jacobian)(double t, const double* y, double* J, const void* system);  // row-major
  const void* system;
};

class CvodeCore {
 public:
  CvodeCore(int n, double rtol, const double* atol, const StepControl& ctl);
  ~CvodeCore();
  CvodeCore(CvodeCore&&) noexcept;
  CvodeCore& operator=(CvodeCore&&) noexcept;
  CvodeCore(const CvodeCore&) = delete;
  CvodeCore& operator=(const CvodeCore&) = delete;

  Outcome integrate(const CvodeCallbacks& cb, double t0, double t1, double* y, double& h,
                    Stats& st);
  /// CVODE's message for the last failure ("" if none).
  const std::string& message() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace detail

/// One CVODE instance for systems of size N with fixed tolerances; not thread-safe (the batch
/// makes one per thread).
template <int N>
class CvodeSolver {
 public:
  CvodeSolver(const Tolerances<N>& tol, const StepControl& ctl)
      : core_(N, tol.rtol, tol.atol, ctl), fixed_(ctl.fixed_step > 0.0) {}

  /// As Dopri5::integrate, except that CVODE always estimates its own first step (it restarts
  /// at order 1 for every system); on return h is the step CVODE would try next. CVODE has no
  /// fixed-step mode: StepControl::fixed_step > 0 gives invalid_input.
  template <OdeSystem S>
  Outcome integrate(const S& sys, double t0, double t1, double* y, double& h, Stats& st) {
    static_assert(S::size == N, "system size differs from the solver's");
    if (fixed_ || !(t1 >= t0) || !sys.admissible(y)) return {Status::invalid_input, t0};
    if (t1 == t0) return {Status::ok, t1};
    const detail::CvodeCallbacks cb{&rhs<S>, &jacobian<S>, &sys};
    return core_.integrate(cb, t0, t1, y, h, st);
  }

  const std::string& message() const { return core_.message(); }

 private:
  template <class S>
  static int rhs(double t, const double* y, double* f, const void* p) {
    const S& s = *static_cast<const S*>(p);
    if (!s.admissible(y)) return 1;
    s.rhs(t, y, f);
    return detail::all_finite<N>(f) ? 0 : 2;
  }
  template <class S>
  static void jacobian(double t, const double* y, double* J, const void* p) {
    static_cast<const S*>(p)->jacobian(t, y, J);
  }

  detail::CvodeCore core_;
  bool fixed_;
};

/// Tag for the batch (solvers/batch.hpp).
struct Cvode {
  static constexpr const char* name = "cvode";
};

}  // namespace bubbly::ode
