#pragma once
// The verification cases of verification.md as functions that run a case and return what it
// measured beside what the outside reference says, so that the tests (which assert) and
// `bubbly validate` (which prints the table) share one measurement. Each reference is a closed
// form evaluated here, never a stored number; its source is named where it is computed.
#include <functional>
#include <string>
#include <vector>

namespace bubbly::validation {

// ---- Linear waves in the bubbly liquid (verification.md, "Bubbly liquid") ----

/// Wood's equilibrium sound speed, 1/(rho c^2) = K/(gamma p) + (1 - K)/(rho_l c_l^2), of the
/// default liquid (water, Tait) at pressure p with gas concentration K, m/s (A. B. Wood, A
/// Textbook of Sound, 1930).
double wood_speed(double K, double p = 101325.0, double gamma = 1.4);

/// A weak release (1% of an atmosphere) into a bubbly layer at 1 atm on the grid: the speed of
/// the pressure jump's midpoint between snapshots at t0 and t1.
struct WoodCase {
  double K0, length;
  long cells;
  double t0, t1;
};
std::vector<WoodCase> wood_cases(bool quick);
/// The midpoint's speed, m/s (NaN when the midpoint was not found at both times).
double wood_midpoint_speed(const WoodCase& c);

/// The linear bubbly medium of the dispersion case: 1 atm, K0 = 1e-4, R0 = 5 um, gamma = 1.4,
/// the default liquid.
struct BubblyMedium {
  double p0 = 101325.0, K0 = 1e-4, R0 = 5e-6, gamma = 1.4;
  double rho_l() const;   ///< liquid density at p0, kg/m^3
  double c_l() const;     ///< liquid sound speed at p0, m/s
  double omega0() const;  ///< Minnaert, sqrt(3 gamma p0 / (rho_l R0^2)), rad/s
  /// Top of the opaque band, omega0^2 + 3 K0 c_l^2 / R0^2, rad/s.
  double omega_top() const;
  /// k^2 / omega^2 = 1/c_l^2 + 3 K0 / [R0^2 (omega0^2 - omega^2)]: the inviscid van
  /// Wijngaarden relation (J. Fluid Mech. 33 (1968) 465; Commander & Prosperetti, J. Acoust.
  /// Soc. Am. 85 (1989) 732, without damping), 1/m^2. Negative in the band: evanescent.
  double k_squared(double omega) const;
};

/// A harmonic drive of the free boundary of a grid layer at 1 atm; pressure recorded at
/// stations over an integer number of periods once the onset has passed them and before
/// anything reflected by the wall is back; amplitude and phase at the drive frequency by
/// projection on sin and cos (a lock-in), the wavenumber and decay rate fitted along depth.
struct DispersionMeasurement {
  double frequency = 0.0;             ///< Hz
  double k_squared_expected = 0.0;    ///< 1/m^2 from the relation
  double phase_speed = 0.0;           ///< omega / (measured Re k), m/s
  double phase_speed_expected = 0.0;  ///< omega / sqrt(k^2), m/s (NaN in the band)
  double decay_rate = 0.0;            ///< measured: amplitude ~ exp(-decay_rate depth), 1/m
  double decay_expected = 0.0;        ///< sqrt(-k^2) in the band, 0 outside, 1/m
  double amplitude_ratio = 0.0;       ///< amplitude at the deepest station / the shallowest
  double depth_span = 0.0;            ///< deepest - shallowest station, m
  long cells = 0;
  double length = 0.0;  ///< layer, m
};
/// `cells_per_length`: cells per wavelength (or per decay length in the band).
/// `extra_settle_periods`: periods more to wait after the onset before the lock-in's window.
/// The inviscid bubbles near the driven boundary keep ringing at about f0 after the onset, and
/// that ringing disperses only slowly (its group velocity is near 0); in the band it leaks
/// into the 8-period lock-in and biases the decay rate: -1.0% with no extra periods, -0.03%
/// with 32 (docs/validation.md).
DispersionMeasurement measure_dispersion(const BubblyMedium& medium, double frequency,
                                         double cells_per_length = 40.0,
                                         double extra_settle_periods = 0.0);
/// The frequencies verification.md asks for: below 0.5 f0, inside the band, above 1.5 f_top.
std::vector<double> dispersion_frequencies(const BubblyMedium& medium, bool quick);

// ---- The table of `bubbly validate` ----

struct Check {
  std::string case_name, quantity, unit;
  double measured = 0.0, expected = 0.0;
  double tolerance = 0.0;  ///< relative unless `absolute`
  bool absolute = false;
  /// A bound rather than a match: pass when measured <= expected (below) or >= (above).
  enum class Kind { match, below, above } kind = Kind::match;
  bool pass() const;
};

struct Case {
  std::string name;
  std::string source;                                 ///< the outside reference
  std::function<std::vector<Check>(bool quick)> run;  ///< quick: the coarse version
};

/// Every case of verification.md that `bubbly validate` runs, in table order.
std::vector<Case> cases();

/// The pass/fail table, Markdown (docs/validation.md has one).
std::string table(const std::vector<Check>& checks);

}  // namespace bubbly::validation
