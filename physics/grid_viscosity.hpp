#pragma once
// Artificial viscosity of a cell of a 1D Lagrangian grid: the quadratic term of von Neumann and
// Richtmyer (J. Appl. Phys. 21 (1950) 232), which spreads a shock over a few cells whatever its
// strength, and the linear term of Landshoff (Los Alamos report LA-1930, 1955), which damps the
// oscillations the quadratic one leaves behind a weak shock:
//     q = rho (c_quadratic du^2 + c_linear c |du|)   when du < 0 (the cell is compressed),
//     q = 0                                          otherwise,
// with du = u_right - u_left the velocity jump across the cell and c its signal speed. q is
// added to the pressure in the momentum equation only. It vanishes in expansion, so a
// rarefaction (the release) is computed without it.
#include <cmath>

#include "physics/host_device.hpp"

namespace bubbly {

struct GridViscosity {
  double c_quadratic = 1.0;  ///< von Neumann-Richtmyer coefficient
  double c_linear = 0.0;     ///< Landshoff coefficient
};

/// q of a cell of mixture density rho, signal speed c and velocity jump du, Pa.
BUBBLY_HD inline double grid_viscosity(const GridViscosity& v, double rho, double c, double du) {
  if (!(du < 0.0)) return 0.0;
  return rho * (v.c_quadratic * du * du - v.c_linear * c * du);
}

/// The largest stable explicit step of that cell, s: the acoustic bound dx/c lowered by the
/// viscous diffusion q adds, whose coefficient is nu = dx (c_quadratic |du| + c_linear c)
/// (explicit diffusion needs dt <= dx^2 / (2 nu)); the two combined as one signal speed.
BUBBLY_HD inline double grid_stable_step(const GridViscosity& v, double dx, double c, double du) {
  const double diffusive = du < 0.0 ? 2.0 * (v.c_quadratic * (-du) + v.c_linear * c) : 0.0;
  return dx / (c + diffusive);
}

}  // namespace bubbly
