// Linear waves in the bubbly liquid (verification.md), on the Lagrangian grid (kind "grid")
// with the full bubble dynamics; the measurements are framework/validation.cpp's, shared with
// `bubbly validate`. Outside references:
//   - Wood's relation 1/(rho c^2) = K/(gamma p) + (1 - K)/(rho_l c_l^2) (A. B. Wood, A Textbook
//     of Sound, 1930), evaluated here and against verification.md's numbers;
//   - the inviscid dispersion relation k^2/omega^2 = 1/c_l^2 + 3 K0 / [R0^2 (omega0^2 -
//     omega^2)] (van Wijngaarden, J. Fluid Mech. 33 (1968) 465; Commander & Prosperetti, J.
//     Acoust. Soc. Am. 85 (1989) 732, with their damping set to zero).
#include <catch2/catch.hpp>
#include <cmath>
#include <iostream>
#include <numbers>

#include "framework/validation.hpp"
#include "support.hpp"

using namespace bubbly;
using namespace bubbly::validation;

TEST_CASE("Wood speed at 1 atm for K0 = 1e-4, 1e-3, 1e-2", "[waves][wood]") {
  // verification.md's values, then the relation itself
  CHECK(wood_speed(1e-4) == Approx(932.8).epsilon(1e-3));
  CHECK(wood_speed(1e-3) == Approx(365.5).epsilon(1e-3));
  CHECK(wood_speed(1e-2) == Approx(119.3).epsilon(1e-3));
  // A weak release (1% of an atmosphere) into the layer at rest: a step holds every frequency,
  // but its midpoint travels at the low-frequency, equilibrium speed once the wave has run many
  // bubble-resonance wavelengths (f0 = 0.65 MHz for R0 = 5 um at 1 atm); the precursor at the
  // frozen speed and the ringing behind are on either side of it. The speed is the slope of
  // the midpoint's depth between the first and the last snapshot.
  for (const WoodCase& c : wood_cases(false)) {
    const double speed = wood_midpoint_speed(c);
    std::cout << fmt::format("K0 = {:g}: midpoint speed {:.2f} m/s, Wood {:.2f} m/s ({:+.2f}%)\n",
                             c.K0, speed, wood_speed(c.K0),
                             100.0 * (speed / wood_speed(c.K0) - 1.0));
    INFO("K0 = " << c.K0);
    CHECK(speed == Approx(wood_speed(c.K0)).epsilon(0.02));
  }
}

TEST_CASE("dispersion relation: the opaque band of K0 = 1e-4, R0 = 5 um at 1 atm",
          "[waves][dispersion]") {
  const BubblyMedium medium;
  const double f0 = medium.omega0() / (2 * std::numbers::pi);
  const double f_top = medium.omega_top() / (2 * std::numbers::pi);
  // verification.md: the band is 0.657-1.056 MHz
  CHECK(f0 == Approx(0.657e6).epsilon(1e-3));
  CHECK(f_top == Approx(1.056e6).epsilon(1e-3));
  for (double f : dispersion_frequencies(medium, true)) {
    const DispersionMeasurement m = measure_dispersion(medium, f, 20.0);
    std::cout << fmt::format(
        "f = {:.4f} MHz ({} cells, {:.2f} mm): phase speed {:.2f} m/s (relation {:.2f}), "
        "decay {:.1f} 1/m (relation {:.1f}), amplitude ratio over {:.3f} mm {:.3e}\n",
        f / 1e6, m.cells, 1e3 * m.length, m.phase_speed, m.phase_speed_expected, m.decay_rate,
        m.decay_expected, 1e3 * m.depth_span, m.amplitude_ratio);
    INFO("f = " << f);
    if (m.k_squared_expected > 0) {
      // verification.md: within 5%. Inviscid and outside the band, the wave keeps its
      // amplitude: the decay over the stations is a small fraction of the wavenumber.
      CHECK(m.phase_speed == Approx(m.phase_speed_expected).epsilon(0.05));
      CHECK(std::abs(m.decay_rate) < 1e-2 * std::sqrt(m.k_squared_expected));
    } else {
      // In the band k is imaginary: no wave propagates, the field falls as exp(-|k| depth)
      // from the driven boundary. That decay is the band's "strong attenuation" (the model has
      // no dissipation); its rate against |k|, and the amplitude down by more than 5 over
      // 2.5 decay lengths. (Here, without extra settling, the rate is about 1% low: the
      // onset's ringing near f0, measure_dispersion; `bubbly validate` waits it out.)
      CHECK(m.decay_rate == Approx(m.decay_expected).epsilon(0.1));
      CHECK(m.amplitude_ratio < 0.2);
    }
  }
}

// Not in ctest (hidden tag; about 1 min): the in-band decay rate against the wait before the
// lock-in's window, the table of docs/grid-solver.md. Run with
//   build/tests/test_linear_waves "[settle]"
TEST_CASE("dispersion relation: the in-band decay rate once the onset's ringing has left",
          "[.][settle]") {
  const BubblyMedium medium;
  const double f0 = medium.omega0() / (2 * std::numbers::pi);
  const double f_top = medium.omega_top() / (2 * std::numbers::pi);
  const double f = 0.5 * (f0 + f_top);
  double last = 0.0, expected = 0.0;
  for (double extra : {0.0, 8.0, 16.0, 32.0}) {
    const DispersionMeasurement m = measure_dispersion(medium, f, 20.0, extra);
    std::cout << fmt::format("{:2.0f} periods more: decay {:.1f} 1/m (relation {:.1f}), {:+.2f}%\n",
                             extra, m.decay_rate, m.decay_expected,
                             100.0 * (m.decay_rate / m.decay_expected - 1.0));
    last = m.decay_rate;
    expected = m.decay_expected;
  }
  // The inviscid van Wijngaarden relation's |k| (as above), once the transient is gone.
  CHECK(last == Approx(expected).epsilon(1e-3));
}
