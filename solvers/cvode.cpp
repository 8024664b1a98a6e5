// CVODE adapter (see cvode.hpp). Written against SUNDIALS 6.4.
#include "solvers/cvode.hpp"

#include <cvode/cvode.h>
#include <nvector/nvector_serial.h>
#include <sunlinsol/sunlinsol_dense.h>
#include <sunmatrix/sunmatrix_dense.h>

#include <stdexcept>
#include <vector>

namespace bubbly::ode::detail {

struct CvodeCore::Impl {
  int n = 0;
  SUNContext ctx = nullptr;
  void* mem = nullptr;
  N_Vector y = nullptr;
  N_Vector atol = nullptr;
  SUNMatrix A = nullptr;
  SUNLinearSolver LS = nullptr;
  CvodeCallbacks cb{};
  int last_rhs_code = 0;
  std::string message;
  std::vector<double> jac_rows;
  double h_min = 0.0;

  static int rhs(sunrealtype t, N_Vector y, N_Vector f, void* user) {
    auto* im = static_cast<Impl*>(user);
    const int r = im->cb.rhs(t, N_VGetArrayPointer(y), N_VGetArrayPointer(f), im->cb.system);
    if (r != 0) im->last_rhs_code = r;
    return r;
  }

  static int jacobian(sunrealtype t, N_Vector y, N_Vector, SUNMatrix J, void* user, N_Vector,
                      N_Vector, N_Vector) {
    auto* im = static_cast<Impl*>(user);
    const int n = im->n;
    im->cb.jacobian(t, N_VGetArrayPointer(y), im->jac_rows.data(), im->cb.system);
    for (int j = 0; j < n; ++j) {
      sunrealtype* col = SUNDenseMatrix_Column(J, j);
      for (int i = 0; i < n; ++i) col[i] = im->jac_rows[static_cast<size_t>(i * n + j)];
    }
    return 0;
  }

  // CVODE reports through this instead of stderr: a failing system is the batch's business.
  static void error_handler(int, const char* module, const char* function, char* msg, void* user) {
    auto* im = static_cast<Impl*>(user);
    im->message = std::string(module ? module : "CVODE") + "::" + (function ? function : "") +
                  ": " + (msg ? msg : "");
  }

  void release() {
    if (mem) CVodeFree(&mem);
    if (LS) SUNLinSolFree(LS);
    if (A) SUNMatDestroy(A);
    if (y) N_VDestroy(y);
    if (atol) N_VDestroy(atol);
    if (ctx) SUNContext_Free(&ctx);
    mem = nullptr;
    LS = nullptr;
    A = nullptr;
    y = atol = nullptr;
  }
};

namespace {
void check(int flag, const char* what) {
  if (flag < 0) throw std::runtime_error(std::string("CVODE setup failed in ") + what);
}
}  // namespace

CvodeCore::CvodeCore(int n, double rtol, const double* atol, const StepControl& ctl)
    : impl_(std::make_unique<Impl>()) {
  Impl& im = *impl_;
  im.n = n;
  im.jac_rows.assign(static_cast<size_t>(n * n), 0.0);
  try {
    check(SUNContext_Create(nullptr, &im.ctx), "SUNContext_Create");
    im.y = N_VNew_Serial(n, im.ctx);
    im.atol = N_VNew_Serial(n, im.ctx);
    if (!im.y || !im.atol) throw std::runtime_error("CVODE setup failed in N_VNew_Serial");
    for (int k = 0; k < n; ++k) {
      NV_Ith_S(im.y, k) = 1.0;
      NV_Ith_S(im.atol, k) = atol[k];
    }
    im.mem = CVodeCreate(CV_BDF, im.ctx);
    if (!im.mem) throw std::runtime_error("CVODE setup failed in CVodeCreate");
    check(CVodeSetErrHandlerFn(im.mem, &Impl::error_handler, &im), "CVodeSetErrHandlerFn");
    check(CVodeInit(im.mem, &Impl::rhs, 0.0, im.y), "CVodeInit");
    check(CVodeSVtolerances(im.mem, rtol, im.atol), "CVodeSVtolerances");
    im.A = SUNDenseMatrix(n, n, im.ctx);
    im.LS = SUNLinSol_Dense(im.y, im.A, im.ctx);
    if (!im.A || !im.LS) throw std::runtime_error("CVODE setup failed in SUNLinSol_Dense");
    check(CVodeSetLinearSolver(im.mem, im.LS, im.A), "CVodeSetLinearSolver");
    check(CVodeSetJacFn(im.mem, &Impl::jacobian), "CVodeSetJacFn");
    check(CVodeSetUserData(im.mem, &im), "CVodeSetUserData");
    check(CVodeSetMaxNumSteps(im.mem, ctl.max_steps), "CVodeSetMaxNumSteps");
    im.h_min = ctl.h_min;
    if (ctl.h_max > 0.0) check(CVodeSetMaxStep(im.mem, ctl.h_max), "CVodeSetMaxStep");
  } catch (...) {
    im.release();
    throw;
  }
}

CvodeCore::~CvodeCore() {
  if (impl_) impl_->release();
}
CvodeCore::CvodeCore(CvodeCore&&) noexcept = default;
CvodeCore& CvodeCore::operator=(CvodeCore&&) noexcept = default;

const std::string& CvodeCore::message() const { return impl_->message; }

Outcome CvodeCore::integrate(const CvodeCallbacks& cb, double t0, double t1, double* y, double& h,
                             Stats& st) {
  Impl& im = *impl_;
  im.cb = cb;
  im.last_rhs_code = 0;
  im.message.clear();
  sunrealtype* yv = N_VGetArrayPointer(im.y);
  for (int k = 0; k < im.n; ++k) yv[k] = y[k];
  if (CVodeReInit(im.mem, t0, im.y) < 0) return {Status::solver_error, t0};
  // After CVodeReInit CVODE restarts at order 1, where the step it last took (at up to order
  // 5) is too long: passing it in costs rejected steps (measured on the IKW batch: up to 10%
  // more RHS evaluations). CVODE's own first-step estimate is used instead; h is only output.
  CVodeSetInitStep(im.mem, 0.0);
  CVodeSetStopTime(im.mem, t1);
  // The same floor as the other integrators (detail::min_step): without it CVODE creeps
  // towards a singularity with ever smaller steps until it runs out of steps.
  StepControl floor;
  floor.h_min = im.h_min;
  CVodeSetMinStep(im.mem, detail::min_step(floor, t0, t1));

  sunrealtype t_reached = t0;
  const int flag = CVode(im.mem, t1, im.y, &t_reached, CV_NORMAL);
  for (int k = 0; k < im.n; ++k) y[k] = yv[k];

  // CVodeReInit resets CVODE's counters, so these are this system's.
  long nst = 0, nfe = 0, nfe_ls = 0, netf = 0, ncfn = 0, nni = 0, nje = 0, nsetups = 0;
  CVodeGetNumSteps(im.mem, &nst);
  CVodeGetNumRhsEvals(im.mem, &nfe);
  CVodeGetNumLinRhsEvals(im.mem, &nfe_ls);
  CVodeGetNumErrTestFails(im.mem, &netf);
  CVodeGetNumNonlinSolvConvFails(im.mem, &ncfn);
  CVodeGetNumNonlinSolvIters(im.mem, &nni);
  CVodeGetNumJacEvals(im.mem, &nje);
  CVodeGetNumLinSolvSetups(im.mem, &nsetups);
  st.steps += nst;
  st.rhs_evals += nfe + nfe_ls;
  st.rejected += netf + ncfn;
  st.newton_iterations += nni;
  st.jac_evals += nje;
  st.lu_decompositions += nsetups;  // the dense solver factorises at every setup

  sunrealtype h_next = 0.0;
  if (CVodeGetCurrentStep(im.mem, &h_next) >= 0 && h_next > 0.0) h = h_next;

  if (flag >= 0) {
    im.message.clear();
    return {Status::ok, t1};
  }
  const Status rhs_status = im.last_rhs_code == 2 ? Status::not_finite : Status::not_admissible;
  switch (flag) {
    case CV_TOO_MUCH_WORK:
      return {Status::too_many_steps, t_reached};
    case CV_ERR_FAILURE:
      return {Status::step_size_underflow, t_reached};
    case CV_CONV_FAILURE:
      return {im.last_rhs_code != 0 ? rhs_status : Status::convergence_failure, t_reached};
    case CV_RHSFUNC_FAIL:
    case CV_FIRST_RHSFUNC_ERR:
    case CV_REPTD_RHSFUNC_ERR:
    case CV_UNREC_RHSFUNC_ERR:
      return {rhs_status, t_reached};
    case CV_LSETUP_FAIL:
    case CV_LSOLVE_FAIL:
      return {Status::singular_matrix, t_reached};
    default:
      return {Status::solver_error, t_reached};
  }
}

}  // namespace bubbly::ode::detail
