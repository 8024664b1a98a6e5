#pragma once
// Keller-Miksis equation: a bubble in a weakly compressible liquid of sound speed c_l, to first
// order in the wall Mach number (J. B. Keller and M. Miksis, J. Acoust. Soc. Am. 68 (1980)
// 628; model.md §6):
//     (1 - R'/c) R R'' + (3/2)(1 - R'/(3c)) R'^2
//         = (1 + R'/c) (p_B - p_inf(t + R/c)) / rho_l + R/(rho_l c) dp_B/dt,
// with p_B = p_g + p_v - 2 sigma/R - 4 mu R'/R (physics/bubble_wall.hpp). As in the original,
// the far-field pressure is taken at the retarded time t + R/c and only p_B is differentiated
// in time; dp_B/dt holds R'' through the viscous term, which is moved to the left-hand side:
//     [(1 - R'/c) R + 4 mu/(rho_l c)] R''
//         = (1 + R'/c)(p_B - p_inf)/rho_l - (3/2)(1 - R'/(3c)) R'^2
//           + R/(rho_l c) [dp_g/dR R' + 2 sigma R'/R^2 + 4 mu R'^2/R^2].
// Linearised about equilibrium it adds the acoustic radiation damping omega0^2 R0/(2c) to the
// viscous 2 mu/(rho_l R0^2); for c -> infinity it is Rayleigh-Plesset.
#include <cmath>

#include "physics/bubble_wall.hpp"
#include "physics/far_field_pressure.hpp"
#include "physics/host_device.hpp"
#include "physics/polytropic_gas.hpp"

namespace bubbly {

struct KellerMiksisSystem {
  static constexpr int size = 2;  ///< y = (R, R')

  PolytropicGas gas;
  BubbleWall wall{};       ///< vapour pressure, surface tension, viscosity
  double rho_l = 1000.0;   ///< liquid density, kg/m^3
  double c_l = 1500.0;     ///< liquid sound speed, m/s
  FarFieldPressure far{};  ///< p_inf(t), taken at the retarded time t + R/c_l

  /// Left-hand coefficient of R'' and right-hand side, so that R'' = rhs / lhs.
  struct Balance {
    double lhs, rhs;
  };

  BUBBLY_HD Balance balance(double t, double R, double Rdot) const {
    const double p_g = polytropic_gas_pressure(gas, R);
    const double p_B = bubble_wall_pressure(wall, p_g, R, Rdot);
    const double p_far = far_field_pressure(far, t + R / c_l);
    const double m = Rdot / c_l;
    const double dpB_dt_rest = polytropic_gas_pressure_slope(gas, R, p_g) * Rdot +
                               (2.0 * wall.sigma * Rdot + 4.0 * wall.mu * Rdot * Rdot) / (R * R);
    const double lhs = (1.0 - m) * R + 4.0 * wall.mu / (rho_l * c_l);
    const double rhs = (1.0 + m) * (p_B - p_far) / rho_l - 1.5 * (1.0 - m / 3.0) * Rdot * Rdot +
                       R / (rho_l * c_l) * dpB_dt_rest;
    return {lhs, rhs};
  }

  BUBBLY_HD void rhs(double t, const double* y, double* f) const {
    const Balance b = balance(t, y[0], y[1]);
    f[0] = y[1];
    f[1] = b.rhs / b.lhs;
  }

  BUBBLY_HD void jacobian(double t, const double* y, double* J) const {
    const double R = y[0], Rdot = y[1];
    const double c = c_l, m = Rdot / c;
    const double p_g = polytropic_gas_pressure(gas, R);
    const double dpg = polytropic_gas_pressure_slope(gas, R, p_g);
    const double d2pg = polytropic_gas_pressure_curvature(gas, R, p_g);
    const double p_B = bubble_wall_pressure(wall, p_g, R, Rdot);
    const double p_far = far_field_pressure(far, t + R / c);
    const double p_far_rate = far_field_pressure_rate(far, t + R / c);
    const double s = wall.sigma, mu = wall.mu;
    const double R2 = R * R;
    const double rest = dpg * Rdot + (2.0 * s * Rdot + 4.0 * mu * Rdot * Rdot) / R2;
    const double lhs = (1.0 - m) * R + 4.0 * mu / (rho_l * c);
    const double rhs = (1.0 + m) * (p_B - p_far) / rho_l - 1.5 * (1.0 - m / 3.0) * Rdot * Rdot +
                       R / (rho_l * c) * rest;
    const double a = rhs / lhs;

    const double dpB_dR = bubble_wall_pressure_dR(wall, dpg, R, Rdot);
    const double drest_dR =
        d2pg * Rdot - 2.0 * (2.0 * s * Rdot + 4.0 * mu * Rdot * Rdot) / (R2 * R);
    const double drhs_dR = (1.0 + m) * (dpB_dR - p_far_rate / c) / rho_l + rest / (rho_l * c) +
                           R / (rho_l * c) * drest_dR;
    const double dlhs_dR = 1.0 - m;

    const double dpB_dRdot = bubble_wall_pressure_dRdot(wall, R);
    const double drest_dRdot = dpg + (2.0 * s + 8.0 * mu * Rdot) / R2;
    const double drhs_dRdot = (p_B - p_far) / (rho_l * c) + (1.0 + m) * dpB_dRdot / rho_l -
                              3.0 * Rdot + 1.5 * Rdot * Rdot / c + R / (rho_l * c) * drest_dRdot;
    const double dlhs_dRdot = -R / c;

    J[0] = 0.0;
    J[1] = 1.0;
    J[2] = (drhs_dR - a * dlhs_dR) / lhs;
    J[3] = (drhs_dRdot - a * dlhs_dRdot) / lhs;
  }

  BUBBLY_HD void time_derivative(double t, const double* y, double* ft) const {
    const double R = y[0], Rdot = y[1];
    const double lhs = (1.0 - Rdot / c_l) * R + 4.0 * wall.mu / (rho_l * c_l);
    ft[0] = 0.0;
    ft[1] = -(1.0 + Rdot / c_l) * far_field_pressure_rate(far, t + R / c_l) / (rho_l * lhs);
  }

  /// The first-order expansion in R'/c needs the wall slower than sound.
  BUBBLY_HD bool admissible(const double* y) const {
    return y[0] > 0.0 && std::isfinite(y[0]) && std::isfinite(y[1]) && y[1] < c_l;
  }
};

}  // namespace bubbly
