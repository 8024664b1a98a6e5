// The batch interface: selection by name, per-system failure handling, layout, threads, step
// sizes kept between calls, statistics, and the small LU against Eigen's.
#include <Eigen/Dense>
#include <catch2/catch.hpp>
#include <cmath>
#include <cstdio>
#include <iostream>
#include <random>
#include <sstream>

#include "physics/ikw_particle.hpp"
#include "physics/rayleigh.hpp"
#include "solvers/batch.hpp"
#include "solvers/small_lu.hpp"
#include "test_ode_support.hpp"

using namespace bubbly;
using namespace bubbly::ode;

namespace {

constexpr double R0 = 5e-6, rho = 1000.0, dp = 1e5;

// A Rayleigh bubble whose right-hand side turns to NaN after t_nan: a law that breaks down.
struct FaultyBubble {
  static constexpr int size = 2;
  RayleighSystem base;
  double t_nan = INFINITY;

  void rhs(double t, const double* y, double* f) const {
    base.rhs(t, y, f);
    if (t > t_nan) f[1] = NAN;
  }
  void jacobian(double t, const double* y, double* J) const { base.jacobian(t, y, J); }
  void time_derivative(double t, const double* y, double* ft) const {
    base.time_derivative(t, y, ft);
  }
  bool admissible(const double* y) const { return base.admissible(y); }
};

// Rayleigh (1917): the empty bubble reaches R = 0 at t_c = 0.91468 R0 sqrt(rho/dp).
const double t_collapse = std::sqrt(1.5) * std::tgamma(5.0 / 6) * std::tgamma(0.5) /
                          std::tgamma(4.0 / 3) / 3 * R0 * std::sqrt(rho / dp);

std::vector<FaultyBubble> make_batch(int count, int empty, int broken, double t_nan) {
  std::vector<FaultyBubble> b;
  for (int i = 0; i < count; ++i) {
    // Healthy bubbles: gas at 0.3 .. 1.0 of dp, so they collapse and rebound.
    FaultyBubble s{{{(0.3 + 0.1 * i) * dp, R0, 1.4}, 0.0, rho, {dp}}};
    if (i == empty) s.base.gas.p_g0 = 0.0;  // nothing stops the collapse: R reaches 0
    if (i == broken) s.t_nan = t_nan;
    b.push_back(s);
  }
  return b;
}

const Tolerances<2> tol{1e-8, {1e-14, 1e-8}};

}  // namespace

TEST_CASE("integrators are chosen by name", "[ode][batch]") {
  CHECK(parse_method("dopri5") == Method::dopri5);
  CHECK(parse_method("rosenbrock") == Method::rosenbrock);
  CHECK(parse_method("cvode") == Method::cvode);
  CHECK(parse_method("rk4") == Method::rk4);
  for (const auto& e : method_table) CHECK(parse_method(method_name(e.method)) == e.method);
  CHECK_FALSE(find_method("euler").has_value());
  try {
    parse_method("Dopri5");
    FAIL("no exception for an unknown name");
  } catch (const std::invalid_argument& e) {
    const std::string what = e.what();
    CHECK(what.find("\"Dopri5\"") != std::string::npos);
    CHECK(what.find("dopri5, rosenbrock, cvode, rk4") != std::string::npos);
  }
}

TEST_CASE("a failing system is flagged with index, time and reason, the others finish",
          "[ode][batch]") {
  const int count = 8, empty = 3, broken = 5;
  const double t_nan = 0.4 * t_collapse, t_end = 1.5 * t_collapse;
  const auto systems = make_batch(count, empty, broken, t_nan);
  for (Method m : {Method::dopri5, Method::rosenbrock, Method::cvode}) {
    INFO(method_name(m));
    std::vector<double> y(2 * count), h(count, 0.0);
    std::vector<Status> status(count, Status::solver_error);
    for (int i = 0; i < count; ++i) {
      y[i] = R0;
      y[count + i] = 0.0;
    }
    const auto r = integrate_batch(
        m, [&](long i) { return systems[i]; }, count, 0.0, t_end,
        {y.data(), 0, h.data(), status.data()}, tol, {}, 2);
    std::ostringstream msg;
    print_failures(msg, r.failures);
    std::printf("%s:\n%s", std::string(method_name(m)).c_str(), msg.str().c_str());
    print_stats(std::cout, r.stats);

    REQUIRE(r.failures.size() == 2);
    CHECK(r.stats.failures == 2);
    CHECK(r.failures[0].index == empty);
    CHECK(r.failures[1].index == broken);
    CHECK(status[empty] != Status::ok);
    CHECK(status[broken] != Status::ok);
    // The empty bubble fails where its radius reaches zero, the broken one where its law does.
    CHECK(r.failures[0].t == Approx(t_collapse).epsilon(1e-4));
    CHECK((r.failures[0].status == Status::not_admissible ||
           r.failures[0].status == Status::step_size_underflow ||
           r.failures[0].status == Status::not_finite));
    CHECK(r.failures[1].status == Status::not_finite);
    CHECK(r.failures[1].t == Approx(t_nan).epsilon(1e-6));
    CHECK(r.failures[1].t <= t_nan);
    // A failed system is left at the last state it reached, still admissible.
    CHECK(y[empty] > 0.0);
    CHECK(y[broken] == Approx(y[broken]));

    // Every other system: as if integrated alone (same code, same start: bit for bit).
    for (int i = 0; i < count; ++i) {
      if (i == empty || i == broken) continue;
      CHECK(status[i] == Status::ok);
      double yi[2] = {R0, 0.0}, hi = 0.0;
      Status si = Status::solver_error;
      const auto ri = integrate_batch(
          m, [&](long) { return systems[i]; }, 1, 0.0, t_end, {yi, 1, &hi, &si}, tol, {}, 1);
      REQUIRE(ri.ok());
      CHECK(y[i] == yi[0]);
      CHECK(y[count + i] == yi[1]);
      CHECK(h[i] == hi);
    }
  }
}

TEST_CASE("fixed-step methods fail a system at once on a bad step", "[ode][batch]") {
  const auto systems = make_batch(2, 1, -1, 0.0);
  std::vector<double> y = {R0, R0, 0.0, 0.0}, h(2, 0.0);
  std::vector<Status> status(2);
  StepControl ctl;
  ctl.fixed_step = t_collapse / 50;
  const auto r = integrate_batch(
      Method::rk4, [&](long i) { return systems[i]; }, 2, 0.0, 1.5 * t_collapse,
      {y.data(), 0, h.data(), status.data()}, tol, ctl);
  REQUIRE(r.failures.size() == 1);
  CHECK(r.failures[0].index == 1);
  CHECK((r.failures[0].status == Status::not_admissible ||
         r.failures[0].status == Status::not_finite));
  // The step that fails is the one across (or next to) the collapse.
  CHECK(r.failures[0].t <= t_collapse + ctl.fixed_step);
  CHECK(r.failures[0].t >= t_collapse - 2 * ctl.fixed_step);
  CHECK(status[0] == Status::ok);
}

TEST_CASE("invalid input and step limits are reported, not thrown", "[ode][batch]") {
  const auto systems = make_batch(1, -1, -1, 0.0);
  auto at = [&](long) { return systems[0]; };
  for (Method m : {Method::dopri5, Method::rosenbrock, Method::cvode, Method::rk4}) {
    INFO(method_name(m));
    double y[2] = {-1e-6, 0.0}, h = 1e-9;
    Status s = Status::ok;
    auto r = integrate_batch(m, at, 1, 0.0, 1e-7, {y, 1, &h, &s}, tol, {});
    CHECK(s == Status::invalid_input);
    y[0] = R0;
    r = integrate_batch(m, at, 1, 1e-7, 0.0, {y, 1, &h, &s}, tol, {});
    CHECK(s == Status::invalid_input);
    StepControl few;
    few.max_steps = 5;
    h = 0.0;
    r = integrate_batch(m, at, 1, 0.0, t_collapse, {y, 1, &h, &s}, tol, few);
    if (m == Method::rk4) {
      CHECK(s == Status::invalid_input);  // no step size given
    } else {
      CHECK(s == Status::too_many_steps);
      CHECK(r.failures.at(0).t < t_collapse);
    }
  }
}

TEST_CASE("layout, threads and step sizes carried between calls", "[ode][batch]") {
  const IkwParams p;
  const double rho0 = ikw_initial_density(p);
  const long n = 300, stride = 301;
  auto at = [&](long i) {
    return IkwParticleSystem::make(p, rho0 * (1 - 0.005 - 0.01 * static_cast<double>(i) / n));
  };
  const Tolerances<2> t2{1e-7, {1e-7 * p.R0, 1e-7}};
  for (Method m : {Method::dopri5, Method::rosenbrock, Method::cvode}) {
    INFO(method_name(m));
    std::vector<double> y1(2 * stride, -7.0), y2, h1(n, 0.0), h2(n, 0.0);
    for (long i = 0; i < n; ++i) {
      y1[i] = p.R0;
      y1[stride + i] = 0.0;
    }
    y2 = y1;
    const auto r1 = integrate_batch(m, at, n, 0.0, 2e-6, {y1.data(), stride, h1.data()}, t2, {}, 1);
    const auto r2 = integrate_batch(m, at, n, 0.0, 2e-6, {y2.data(), stride, h2.data()}, t2, {}, 2);
    REQUIRE(r1.ok());
    REQUIRE(r2.ok());
    CHECK(y1 == y2);  // threads change nothing, and the padding slot is left alone
    CHECK(y1[n] == -7.0);
    CHECK(r1.stats.steps == r2.stats.steps);
    CHECK(r1.stats.rhs_evals == r2.stats.rhs_evals);

    // Continuing with the step sizes from the first call: dopri5 and rosenbrock then take no
    // starting-step estimate and no short first steps. (CVODE restarts at order 1 for every
    // system and estimates its own first step: h is only its output.)
    auto y3 = y1;
    auto h3 = h1;
    for (long i = 0; i < n; ++i) CHECK(h1[i] > 0.0);
    const auto fresh = integrate_batch(m, at, n, 2e-6, 4e-6, {y1.data(), stride, nullptr}, t2, {});
    const auto kept = integrate_batch(m, at, n, 2e-6, 4e-6, {y3.data(), stride, h3.data()}, t2, {});
    REQUIRE(fresh.ok());
    REQUIRE(kept.ok());
    if (m != Method::cvode) {
      CHECK(kept.stats.rhs_evals < fresh.stats.rhs_evals);
      // The same solution to within the methods' accuracy at rtol 1e-7 (test_bubble_ikw).
      for (long i = 0; i < n; ++i) CHECK(y3[i] == Approx(y1[i]).epsilon(1e-5));
    } else {
      CHECK(kept.stats.rhs_evals == fresh.stats.rhs_evals);
      CHECK(y3 == y1);
    }
  }
}

TEST_CASE("batch statistics are the sums over systems, CVODE restarts per system", "[ode][batch]") {
  const IkwParams p;
  const auto s = IkwParticleSystem::make(p, 0.99 * ikw_initial_density(p));
  for (Method m : {Method::dopri5, Method::rosenbrock, Method::cvode}) {
    INFO(method_name(m));
    double y1[2] = {p.R0, 0.0};
    const auto one = integrate_batch(m, [&](long) { return s; }, 1, 0.0, 1e-6, {y1, 1}, tol, {});
    std::vector<double> y = {p.R0, p.R0, p.R0, 0.0, 0.0, 0.0};
    const auto three =
        integrate_batch(m, [&](long) { return s; }, 3, 0.0, 1e-6, {y.data(), 0}, tol, {});
    CHECK(three.stats.steps == 3 * one.stats.steps);
    CHECK(three.stats.rejected == 3 * one.stats.rejected);
    CHECK(three.stats.rhs_evals == 3 * one.stats.rhs_evals);
    CHECK(three.stats.jac_evals == 3 * one.stats.jac_evals);
    CHECK(three.stats.lu_decompositions == 3 * one.stats.lu_decompositions);
    CHECK(three.stats.newton_iterations == 3 * one.stats.newton_iterations);
    CHECK(y[2] == y1[0]);
    if (m == Method::dopri5) {
      CHECK(one.stats.jac_evals == 0);
      CHECK(one.stats.rhs_evals == 6 * (one.stats.steps + one.stats.rejected) + 2);
    }
    if (m == Method::rosenbrock) {
      CHECK(one.stats.lu_decompositions == one.stats.steps + one.stats.rejected);
      CHECK(one.stats.jac_evals == one.stats.steps);
    }
    std::ostringstream os;
    print_stats(os, three.stats);
    CHECK(os.str().find("Steps                        = " + std::to_string(three.stats.steps)) !=
          std::string::npos);
  }
}

TEST_CASE("small LU with partial pivoting agrees with Eigen's", "[ode][lu]") {
  std::mt19937 gen(12345);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  auto check = [&](auto n_tag) {
    constexpr int N = decltype(n_tag)::value;
    for (int trial = 0; trial < 50; ++trial) {
      Eigen::Matrix<double, N, N, Eigen::RowMajor> A;
      Eigen::Matrix<double, N, 1> b;
      for (int i = 0; i < N; ++i) {
        b(i) = u(gen);
        for (int j = 0; j < N; ++j) A(i, j) = u(gen);
      }
      if (trial == 0 && N > 1) A(0, 0) = 0.0;  // pivoting is needed
      double a[N * N], x[N];
      int piv[N];
      for (int i = 0; i < N; ++i) {
        x[i] = b(i);
        for (int j = 0; j < N; ++j) a[i * N + j] = A(i, j);
      }
      REQUIRE(lu_factor<N>(a, piv));
      lu_solve<N>(a, piv, x);
      const Eigen::Matrix<double, N, 1> xe = A.partialPivLu().solve(b);
      for (int i = 0; i < N; ++i) CHECK(x[i] == Approx(xe(i)).epsilon(1e-10).margin(1e-12));
    }
    double z[N * N] = {};
    int piv[N];
    CHECK_FALSE(lu_factor<N>(z, piv));
  };
  check(std::integral_constant<int, 1>{});
  check(std::integral_constant<int, 2>{});
  check(std::integral_constant<int, 3>{});
  check(std::integral_constant<int, 6>{});
}
