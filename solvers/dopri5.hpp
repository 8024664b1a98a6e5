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

// The stage rows of the Dormand-Prince tableau (the coefficients below, in
// Dopri5Stepper), k2 ... k7, and their nodes; one list for the host's table and the device's
// constant bank.
// clang-format off
#define BUBBLY_DOPRI5_STAGE_WEIGHTS                                                       \
  {{1.0 / 5, 0, 0, 0, 0, 0},                                                              \
   {3.0 / 40, 9.0 / 40, 0, 0, 0, 0},                                                      \
   {44.0 / 45, -56.0 / 15, 32.0 / 9, 0, 0, 0},                                            \
   {19372.0 / 6561, -25360.0 / 2187, 64448.0 / 6561, -212.0 / 729, 0, 0},                 \
   {9017.0 / 3168, -355.0 / 33, 46732.0 / 5247, 49.0 / 176, -5103.0 / 18656, 0},          \
   {35.0 / 384, 0, 500.0 / 1113, 125.0 / 192, -2187.0 / 6784, 11.0 / 84}}
#define BUBBLY_DOPRI5_STAGE_NODES {1.0 / 5, 3.0 / 10, 4.0 / 5, 8.0 / 9, 1.0, 1.0}
// clang-format on
// The same weights by the stage that brings each k: after stage s (which evaluates k_{s+2}),
// row s + 1 + m gains a[s + 1 + m][s + 1] k_{s+2}, m = 0 ... 4; zero past the last row. The
// error's weights likewise, by stage (k2 has none). For the running sums of Dopri5Stepper.
// clang-format off
#define BUBBLY_DOPRI5_UPDATE_WEIGHTS                                                      \
  {{9.0 / 40, -56.0 / 15, -25360.0 / 2187, -355.0 / 33, 0},                               \
   {32.0 / 9, 64448.0 / 6561, 46732.0 / 5247, 500.0 / 1113, 0},                           \
   {-212.0 / 729, 49.0 / 176, 125.0 / 192, 0, 0},                                         \
   {-5103.0 / 18656, -2187.0 / 6784, 0, 0, 0},                                            \
   {11.0 / 84, 0, 0, 0, 0},                                                               \
   {0, 0, 0, 0, 0}}
#define BUBBLY_DOPRI5_ERROR_WEIGHTS                                                       \
  {0, -71.0 / 16695, 71.0 / 1920, -17253.0 / 339200, 22.0 / 525, -1.0 / 40}
// clang-format on
inline constexpr double dopri5_stage_weights[6][6] = BUBBLY_DOPRI5_STAGE_WEIGHTS;
inline constexpr double dopri5_stage_nodes[6] = BUBBLY_DOPRI5_STAGE_NODES;
inline constexpr double dopri5_update_weights[6][5] = BUBBLY_DOPRI5_UPDATE_WEIGHTS;
inline constexpr double dopri5_error_weights[6] = BUBBLY_DOPRI5_ERROR_WEIGHTS;
#if defined(__CUDACC__)
static __constant__ double dopri5_stage_weights_device[6][6] = BUBBLY_DOPRI5_STAGE_WEIGHTS;
static __constant__ double dopri5_stage_nodes_device[6] = BUBBLY_DOPRI5_STAGE_NODES;
static __constant__ double dopri5_update_weights_device[6][5] = BUBBLY_DOPRI5_UPDATE_WEIGHTS;
static __constant__ double dopri5_error_weights_device[6] = BUBBLY_DOPRI5_ERROR_WEIGHTS;
#endif

/// The update table is the stage table read by column: checked where the compiler can.
constexpr bool dopri5_update_weights_match() {
  for (int s = 0; s < 6; ++s)
    for (int m = 0; m < 5; ++m) {
      const int row = s + 1 + m;
      const double expected = row <= 5 ? dopri5_stage_weights[row][s + 1] : 0.0;
      if (dopri5_update_weights[s][m] != expected) return false;
    }
  return true;
}
static_assert(dopri5_update_weights_match(), "the update weights are the stage weights' columns");

/// A table of the method as the code that reads it is compiled: the device's copy in constant
/// memory, or the host's.
#if defined(__CUDA_ARCH__)
#define BUBBLY_DOPRI5_TABLE(name) dopri5_##name##_device
#else
#define BUBBLY_DOPRI5_TABLE(name) dopri5_##name
#endif

/// How the device's rolled stage loop forms each stage's state by default (Dopri5Stepper's
/// RunningSums): from sums kept running as each k arrives, on the device; from the k's kept,
/// on the host (whose loop unrolls and folds the weights).
#if defined(__CUDA_ARCH__)
inline constexpr bool dopri5_running_sums = true;
#else
inline constexpr bool dopri5_running_sums = false;
#endif

template <int N, bool RunningSums = dopri5_running_sums>
struct Dopri5Stepper {
  static constexpr int local_order = 5;
  static constexpr double e1 = 71.0 / 57600, e3 = -71.0 / 16695, e4 = 71.0 / 1920,
                          e5 = -17253.0 / 339200, e6 = 22.0 / 525, e7 = -1.0 / 40;
  static_assert(dopri5_error_weights[1] == e3 && dopri5_error_weights[2] == e4 &&
                    dopri5_error_weights[3] == e5 && dopri5_error_weights[4] == e6 &&
                    dopri5_error_weights[5] == e7,
                "the running form's error weights are the kept form's");
  /// a[s][j], the weight of k_{j+1} in stage s's state (zero where the method has none), and
  /// the stage's node c; s = 0 ... 5 for k2 ... k7. The device reads the tables from constant
  /// memory: the rolled loop's s is not a constant.
  BUBBLY_HD static double stage_weight(int s, int j) {
    return BUBBLY_DOPRI5_TABLE(stage_weights)[s][j];
  }
  BUBBLY_HD static double stage_node(int s) { return BUBBLY_DOPRI5_TABLE(stage_nodes)[s]; }
  BUBBLY_HD static double update_weight(int s, int m) {
    return BUBBLY_DOPRI5_TABLE(update_weights)[s][m];
  }
  BUBBLY_HD static double error_weight(int s) { return BUBBLY_DOPRI5_TABLE(error_weights)[s]; }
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

  /// f at a stage state, unless the state is unusable. Both tests are taken before the one
  /// branch on them (`&`, not `&&`): on the device each branch of a stage is issued in turn on
  /// the path from one right-hand side to the next, and the tests cost a few selects.
  template <class S>
  BUBBLY_HD static Status stage(const S& sys, double t, const double* yt, double* f, Stats& st) {
    const bool finite = all_finite<N>(yt);
    const bool usable = finite & sys.admissible(yt);
    if (!usable) return finite ? Status::not_admissible : Status::not_finite;
    sys.rhs(t, yt, f);
    ++st.rhs_evals;
    return Status::ok;
  }

  template <class S>
  BUBBLY_HD Attempt attempt(const S& sys, double t, const double* y, double h, double* ynew,
                            const Tolerances<N>& tol, Stats& st) {
    if constexpr (RunningSums)
      return attempt_running(sys, t, y, h, ynew, tol, st);
    else
      return attempt_kept(sys, t, y, h, ynew, tol, st);
  }

  /// The stage loop with each stage's sum kept running as the k's arrive: q[m] is the sum of
  /// stage s + m's state so far, and a new k adds its term to every later row and shifts them
  /// down, so that stage s + 1 finds its sum complete in q[0]. Each row gets the same terms in
  /// the same order as attempt_kept's sum, and the error the same as its expression (left to
  /// right): the same bits, without the k's kept for the sums or picked by the rolled s. The
  /// path from one stage's right-hand side to the next stage's state is then one fused
  /// multiply-add and the state's, where the kept form sums up to six terms in a row.
  template <class S>
  BUBBLY_HD Attempt attempt_running(const S& sys, double t, const double* y, double h, double* ynew,
                                    const Tolerances<N>& tol, Stats& st) {
    double q[6][N], e[N];
    BUBBLY_UNROLLED
    for (int m = 0; m < 6; ++m)
      for (int i = 0; i < N; ++i) q[m][i] = stage_weight(m, 0) * k1[i];
    for (int i = 0; i < N; ++i) e[i] = e1 * k1[i];
    BUBBLY_ROLLED_ON_DEVICE
    for (int s = 0; s < 6; ++s) {
      // The stage's weights asked for before its right-hand side, whose result they wait for:
      // on the device the rolled loop reads them from the constant bank by s, and loads placed
      // after the stage's branches would add their latency to the path to the next stage.
      double w[5];
      BUBBLY_UNROLLED
      for (int m = 0; m < 5; ++m) w[m] = update_weight(s, m);
      const double we = error_weight(s);
      // Stage 2's state as y + (h a21) k1, as attempt_kept takes it.
      for (int i = 0; i < N; ++i)
        ynew[i] = s == 0 ? y[i] + h * stage_weight(0, 0) * k1[i] : y[i] + h * q[0][i];
      double f[N];
      const Status s_status = stage(sys, t + stage_node(s) * h, ynew, f, st);
      if (s_status != Status::ok) return {s_status, 0.0};
      for (int i = 0; i < N; ++i) {
        k7[i] = f[i];
        if (s > 0) e[i] += we * f[i];
      }
      BUBBLY_UNROLLED
      for (int m = 0; m < 5; ++m)
        for (int i = 0; i < N; ++i) q[m][i] = q[m + 1][i] + w[m] * f[i];
    }
    if (!estimate_error) return {Status::ok, 0.0};
    for (int i = 0; i < N; ++i) e[i] = h * e[i];
    const double err = error_norm<N>(e, y, ynew, tol);
    if (!std::isfinite(err)) return {Status::not_finite, err};
    return {Status::ok, err};
  }

  /// The stage loop with the k's kept and each stage's sum taken from them.
  template <class S>
  BUBBLY_HD Attempt attempt_kept(const S& sys, double t, const double* y, double h, double* ynew,
                                 const Tolerances<N>& tol, Stats& st) {
    // k[j] is k_{j+2}. Stage s (0 ... 5) evaluates k_{s+2} at y + h * sum_{j<=s} a[s][j] k_{j+1};
    // the last stage's state is the 5th-order solution. The device keeps the stage loop rolled:
    // one copy of the right-hand side in the kernel instead of six, so that a small scene's
    // warps, which wait a quarter of their time for instructions (docs/gpu-tuning-log.md), find
    // it fetched from the second stage on. The host unrolls it, and the weights fold.
    double k[6][N] = {};
    BUBBLY_ROLLED_ON_DEVICE
    for (int s = 0; s < 6; ++s) {
      for (int i = 0; i < N; ++i) {
        double sum = stage_weight(s, 0) * k1[i];
        BUBBLY_UNROLLED
        for (int j = 1; j < 6; ++j)
          if (j <= s) sum += stage_weight(s, j) * k[j - 1][i];
        // Stage 2's state as y + (h a21) k1, in the order the unrolled form took: the CPU's
        // answers stayed the same to the bit.
        ynew[i] = s == 0 ? y[i] + h * stage_weight(0, 0) * k1[i] : y[i] + h * sum;
      }
      double f[N];
      const Status s_status = stage(sys, t + stage_node(s) * h, ynew, f, st);
      if (s_status != Status::ok) return {s_status, 0.0};
      // A register of k is picked by an unrolled compare, not indexed by the rolled s (which
      // would put k in local memory).
      BUBBLY_UNROLLED
      for (int j = 0; j < 6; ++j)
        if (j == s)
          for (int i = 0; i < N; ++i) k[j][i] = f[i];
    }
    for (int i = 0; i < N; ++i) k7[i] = k[5][i];
    if (!estimate_error) return {Status::ok, 0.0};
    double e[N];
    for (int i = 0; i < N; ++i)
      e[i] =
          h * (e1 * k1[i] + e3 * k[1][i] + e4 * k[2][i] + e5 * k[3][i] + e6 * k[4][i] + e7 * k7[i]);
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
    // err is finite and at least 1e-300 here, so fac lies within about [1e-52, 1e52], and h is
    // a step: normal_quotient's range (the two divisions then overlap on the device).
    double fac = normal_quotient(std::exp(expo * log_err - beta * log_err_old), safe);
    fac = max(1.0 / fac_max, min(1.0 / fac_min, fac));
    log_err_old = max(log_err, -9.210340371976184);
    const double h_new = normal_quotient(h, fac);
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
