#pragma once
// Exact solution of the release of a Tait liquid at rest at p1 into p_out through a free
// boundary (a centred simple rarefaction wave; Courant & Friedrichs, Supersonic Flow and Shock
// Waves, 1948, §40-§42). For the Tait law c = c0 (rho/rho0)^((n-1)/2), so the Riemann
// invariant u + 2c/(n-1) is constant across the fan: u = 2 (c1 - c)/(n - 1), and the fan's
// characteristics x - x_b = (u - c) t give c in closed form.
#include <algorithm>

#include "physics/tait.hpp"

namespace bubbly {

struct TaitRelease {
  double c1;      ///< sound speed at p1 (head speed), m/s
  double c_out;   ///< sound speed at p_out
  double u_out;   ///< plateau velocity toward the free boundary, m/s
  double n;

  static TaitRelease from(const Tait& t, double p1, double p_out) {
    const double c1 = tait_sound_speed(t, tait_density(t, p1));
    const double ca = tait_sound_speed(t, tait_density(t, p_out));
    return {c1, ca, 2.0 * (c1 - ca) / (t.n - 1.0), t.n};
  }
  /// Speed of the fan's tail into the liquid, m/s.
  BUBBLY_HD double tail_speed() const { return c_out - u_out; }
};

/// Velocity at distance `d` from the free boundary's initial position (measured into the
/// liquid, d > 0) at time t > 0; positive toward the free boundary.
BUBBLY_HD inline double tait_release_velocity(const TaitRelease& w, double d, double t) {
  const double xi = -d / t;  // (x - x_b)/t
  double c = (2.0 * w.c1 - (w.n - 1.0) * xi) / (w.n + 1.0);
  c = c < w.c_out ? w.c_out : (c > w.c1 ? w.c1 : c);
  return 2.0 * (w.c1 - c) / (w.n - 1.0);
}

}  // namespace bubbly
