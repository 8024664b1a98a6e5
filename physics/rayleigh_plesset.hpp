#pragma once
// Rayleigh-Plesset equation (model.md §6; M. S. Plesset, J. Appl. Mech. 16 (1949) 277; with
// viscosity as in C. E. Brennen, "Cavitation and Bubble Dynamics", Oxford 1995, ch. 2):
//     R R'' + (3/2) R'^2 = (p_g + p_v - 2 sigma/R - 4 mu R'/R - p_inf(t)) / rho_l.
// Viscosity enters only through the wall stress (the flow around a sphere is irrotational), so
// the equation stays an ODE. As a system y = (R, R').
#include <cmath>

#include "physics/bubble_wall.hpp"
#include "physics/far_field_pressure.hpp"
#include "physics/host_device.hpp"
#include "physics/polytropic_gas.hpp"
#include "physics/rayleigh.hpp"

namespace bubbly {

struct RayleighPlessetSystem {
  static constexpr int size = 2;  ///< y = (R, R')

  PolytropicGas gas;
  BubbleWall wall{};       ///< vapour pressure, surface tension, viscosity
  double rho_l = 1000.0;   ///< liquid density, kg/m^3
  FarFieldPressure far{};  ///< p_inf(t)

  BUBBLY_HD void rhs(double t, const double* y, double* f) const {
    const double R = y[0], Rdot = y[1];
    const double p_B = bubble_wall_pressure(wall, polytropic_gas_pressure(gas, R), R, Rdot);
    f[0] = Rdot;
    f[1] = rayleigh_acceleration(R, Rdot, p_B, far_field_pressure(far, t), rho_l);
  }

  BUBBLY_HD void jacobian(double t, const double* y, double* J) const {
    const double R = y[0], Rdot = y[1];
    const double p_g = polytropic_gas_pressure(gas, R);
    const double p_B = bubble_wall_pressure(wall, p_g, R, Rdot);
    const double a = rayleigh_acceleration(R, Rdot, p_B, far_field_pressure(far, t), rho_l);
    const double dpB_dR =
        bubble_wall_pressure_dR(wall, polytropic_gas_pressure_slope(gas, R, p_g), R, Rdot);
    J[0] = 0.0;
    J[1] = 1.0;
    J[2] = (dpB_dR / rho_l - a) / R;
    J[3] = (bubble_wall_pressure_dRdot(wall, R) / rho_l - 3.0 * Rdot) / R;
  }

  BUBBLY_HD void time_derivative(double t, const double* y, double* ft) const {
    ft[0] = 0.0;
    ft[1] = -far_field_pressure_rate(far, t) / (rho_l * y[0]);
  }

  BUBBLY_HD bool admissible(const double* y) const {
    return y[0] > 0.0 && std::isfinite(y[0]) && std::isfinite(y[1]);
  }
};

}  // namespace bubbly
