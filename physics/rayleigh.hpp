#pragma once
// Rayleigh's equation for a spherical bubble in an incompressible, inviscid liquid (seed eq. 3;
// Lord Rayleigh, Phil. Mag. 34 (1917) 94):
//     R R'' + (3/2) R'^2 = (p_B - p_inf(t)) / rho_l,
// with the wall pressure p_B = p_g + p_v of a polytropic gas (corrected exponent, model.md §2)
// and vapour. As an ODE system y = (R, R'), for the solvers in solvers/.
#include <cmath>

#include "physics/far_field_pressure.hpp"
#include "physics/host_device.hpp"
#include "physics/polytropic_gas.hpp"

namespace bubbly {

/// R'' from the momentum balance of the liquid around the bubble, for any wall pressure law.
BUBBLY_HD inline double rayleigh_acceleration(double R, double Rdot, double p_wall, double p_inf,
                                              double rho_l) {
  return ((p_wall - p_inf) / rho_l - 1.5 * Rdot * Rdot) / R;
}

struct RayleighSystem {
  static constexpr int size = 2;  ///< y = (R, R')

  PolytropicGas gas;
  double p_v = 0.0;        ///< vapour pressure, Pa
  double rho_l = 1000.0;   ///< liquid density, kg/m^3
  FarFieldPressure far{};  ///< p_inf(t)

  BUBBLY_HD void rhs(double t, const double* y, double* f) const {
    const double p_g = polytropic_gas_pressure(gas, y[0]);
    f[0] = y[1];
    f[1] = rayleigh_acceleration(y[0], y[1], p_g + p_v, far_field_pressure(far, t), rho_l);
  }

  /// Row-major d f / d y.
  BUBBLY_HD void jacobian(double t, const double* y, double* J) const {
    const double R = y[0], Rdot = y[1];
    const double p_g = polytropic_gas_pressure(gas, R);
    const double a = rayleigh_acceleration(R, Rdot, p_g + p_v, far_field_pressure(far, t), rho_l);
    J[0] = 0.0;
    J[1] = 1.0;
    J[2] = (polytropic_gas_pressure_slope(gas, R, p_g) / rho_l - a) / R;
    J[3] = -3.0 * Rdot / R;
  }

  /// d f / d t (the far-field pressure's rate), for Rosenbrock methods.
  BUBBLY_HD void time_derivative(double t, const double* y, double* ft) const {
    ft[0] = 0.0;
    ft[1] = -far_field_pressure_rate(far, t) / (rho_l * y[0]);
  }

  BUBBLY_HD bool admissible(const double* y) const {
    return y[0] > 0.0 && std::isfinite(y[0]) && std::isfinite(y[1]);
  }
};

}  // namespace bubbly
