// dopri5's two forms of the stage loop take the same steps to the bit: the stage sums taken
// from the k's kept (the host's default) or kept running as each k arrives (the device's,
// solvers/dopri5.hpp RunningSums). The device's form is compiled here for the host, so that CI
// checks its order of operations; the device's own arithmetic is held to the CPU's by
// tests/test_gpu_ode.cpp and tests/test_gpu_sph.cpp on a GPU. The systems are the seed's
// rho-frozen particle over a range of densities and radii, with rejected steps, stages that
// leave the admissible states (a fast collapse), a starting step estimated where h is 0, and
// fixed steps.
#include <catch2/catch.hpp>
#include <cstring>

#include "physics/ikw_particle.hpp"
#include "solvers/dopri5.hpp"

using namespace bubbly;
using namespace bubbly::ode;

namespace {

struct Run {
  double y[2], h;
  Outcome outcome;
  Stats stats;
};

template <bool RunningSums>
Run integrate_with(const IkwParticleSystem& sys, double R, double Rdot, double t0, double t1,
                   double h, const StepControl& ctl) {
  const Tolerances<2> tol{1e-6, {1e-12, 1e-6}};
  Run r{{R, Rdot}, h, {}, {}};
  ode::detail::Dopri5Stepper<2, RunningSums> stepper;
  r.outcome =
      ctl.fixed_step > 0.0
          ? ode::detail::fixed_step_integrate(stepper, sys, t0, t1, r.y, tol, ctl, r.stats)
          : ode::detail::adaptive_integrate(stepper, sys, t0, t1, r.y, r.h, tol, ctl, r.stats);
  return r;
}

bool same_bits(double a, double b) { return std::memcmp(&a, &b, sizeof a) == 0; }

}  // namespace

TEST_CASE("dopri5 takes the same steps with the stage sums kept running or taken from the k's",
          "[ode]") {
  const IkwParams p;
  const IkwParticleSystem base = IkwParticleSystem::make(p, ikw_initial_density(p));
  long rejected = 0, estimated = 0, collapsing = 0;
  for (int k = 0; k < 80; ++k) {
    const double R = p.R0 * (1.0 + 2e-3 * k);
    const IkwParticleSystem sys =
        base.at_density(ikw_initial_density(p) * (1.0 - 1e-3 * k)).about(R);
    StepControl ctl;
    if (k % 5 == 4) ctl.fixed_step = 1e-9;
    // h = 0 asks for the starting-step estimate; 1e-7 is far above what the ringing allows,
    // so that the first attempts are rejected; a wall moving in at 50 m/s with a step of 1e-6
    // takes stages to negative radii, which are not admissible.
    const bool collapse = k % 7 == 6 && ctl.fixed_step == 0.0;
    const double Rdot = collapse ? -50.0 : 0.0;
    const double h = collapse ? 1e-6 : (k % 3 == 0 ? 0.0 : (k % 3 == 1 ? 1e-9 : 1e-7));
    const Run a = integrate_with<false>(sys, R, Rdot, 0.0, 2e-7, h, ctl);
    const Run b = integrate_with<true>(sys, R, Rdot, 0.0, 2e-7, h, ctl);
    CHECK(a.outcome.status == b.outcome.status);
    CHECK(same_bits(a.outcome.t, b.outcome.t));
    CHECK(same_bits(a.y[0], b.y[0]));
    CHECK(same_bits(a.y[1], b.y[1]));
    CHECK(same_bits(a.h, b.h));
    CHECK(a.stats.rhs_evals == b.stats.rhs_evals);
    CHECK(a.stats.steps == b.stats.steps);
    CHECK(a.stats.rejected == b.stats.rejected);
    rejected += a.stats.rejected;
    estimated += h == 0.0 && ctl.fixed_step == 0.0;
    collapsing += collapse && a.stats.rejected > 0;
  }
  // The cases reach what they are meant to: rejections, collapses rejected, estimated starts.
  CHECK(rejected > 0);
  CHECK(collapsing > 0);
  CHECK(estimated > 0);
}
