// Kernel normalisation, derivative and symmetry, and the lattice first moment M1 against the
// values measured independently in model.md §7.
#include <catch2/catch.hpp>
#include <cmath>

#include "physics/kernels.hpp"
#include "physics/vec.hpp"
#include "support.hpp"

using namespace bubbly;

namespace {

/// Integral of W over space, by composite Simpson in r (radial measure for D = 2, 3).
template <class K, int D>
double kernel_integral(double h) {
  const int n = 20000;
  const double rmax = K::support * h, dr = rmax / n;
  double s = 0.0;
  for (int i = 0; i <= n; ++i) {
    const double r = i * dr;
    const double w = (i == 0 || i == n) ? 1.0 : (i % 2 ? 4.0 : 2.0);
    const double measure = D == 1 ? 2.0 : D == 2 ? 2.0 * M_PI * r : 4.0 * M_PI * r * r;
    s += w * measure * K::value(r, h);
  }
  return s * dr / 3.0;
}

template <class K>
void check_derivative(double h) {
  for (double q : {0.1, 0.5, 0.99, 1.01, 1.5, 1.9}) {
    const double r = q * h, e = 1e-6 * h;
    const double fd = (K::value(r + e, h) - K::value(r - e, h)) / (2 * e);
    CHECK(K::derivative(r, h) == Approx(fd).epsilon(1e-6));
  }
  CHECK(K::value(2.0 * h, h) == 0.0);
  CHECK(K::derivative(2.0 * h, h) == 0.0);
}

}  // namespace

TEST_CASE("kernels integrate to one in 1, 2 and 3 dimensions", "[kernel]") {
  const double h = 1.7e-3;
  CHECK(kernel_integral<CubicSpline<1>, 1>(h) == Approx(1.0).epsilon(1e-9));
  CHECK(kernel_integral<CubicSpline<2>, 2>(h) == Approx(1.0).epsilon(1e-9));
  CHECK(kernel_integral<CubicSpline<3>, 3>(h) == Approx(1.0).epsilon(1e-9));
  CHECK(kernel_integral<WendlandC2<1>, 1>(h) == Approx(1.0).epsilon(1e-9));
  CHECK(kernel_integral<WendlandC2<2>, 2>(h) == Approx(1.0).epsilon(1e-9));
  CHECK(kernel_integral<WendlandC2<3>, 3>(h) == Approx(1.0).epsilon(1e-9));
}

TEST_CASE("kernel derivatives match finite differences of the kernel", "[kernel]") {
  check_derivative<CubicSpline<1>>(1e-3);
  check_derivative<CubicSpline<3>>(1e-3);
  check_derivative<WendlandC2<1>>(1e-3);
  check_derivative<WendlandC2<2>>(1e-3);
}

TEST_CASE("kernel gradient is antisymmetric in the pair", "[kernel]") {
  // grad_i W(x_i - x_j) = W'(r) (x_i - x_j)/r must be minus grad_j W(x_j - x_i).
  const double h = 1e-3;
  const Vec<3> xi{{0.3e-3, -0.2e-3, 0.9e-3}}, xj{{-0.4e-3, 0.1e-3, 0.2e-3}};
  const Vec<3> d = xi - xj;
  const double r = std::sqrt(dot(d, d));
  const Vec<3> gi = (CubicSpline<3>::derivative(r, h) / r) * d;
  const Vec<3> dj = xj - xi;
  const Vec<3> gj = (CubicSpline<3>::derivative(r, h) / r) * dj;
  for (int k = 0; k < 3; ++k) CHECK(gi[k] == -gj[k]);
}

TEST_CASE("lattice first moment M1 matches model.md §7", "[kernel][wall]") {
  // M1 = -sum_k k dx W'(k dx) dx, measured for the spec before any code existed.
  struct Case {
    const char* kernel;
    double h_factor, m1;
  };
  for (const Case& c : {Case{"cubic_spline", 1.3, 1.0224}, Case{"cubic_spline", 1.5, 0.9877},
                        Case{"wendland_c2", 1.3, 1.0100}, Case{"cubic_spline", 1.0, 1.0},
                        Case{"cubic_spline", 2.0, 1.0}}) {
    const auto scene = test::scene_from(test::seed_liquid_layer(1e-3, 1e-6),
                                        {fmt::format("sph.kernel={}", c.kernel),
                                         fmt::format("sph.h_factor={}", c.h_factor)});
    ParticleSimulation sim(scene);
    INFO(c.kernel << " h = " << c.h_factor << " dx");
    CHECK(sim.sph().lattice_gradient_moment() == Approx(c.m1).margin(1e-4));
  }
}
