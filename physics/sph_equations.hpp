#pragma once
// The pair terms of weakly compressible SPH (J. J. Monaghan, Rep. Prog. Phys. 68 (2005) 1703):
//
//   continuity:  d rho_i/dt = sum_j m_j (v_i - v_j) . grad_i W_ij                       (2.34)
//   momentum:    d v_i/dt   = -sum_j m_j (P_i/rho_i^2 + P_j/rho_j^2 + Pi_ij) grad_i W_ij   (2.25)
//   viscosity:   Pi_ij = (-alpha c_ij mu_ij + beta mu_ij^2) / rho_ij  when v_ij . r_ij < 0,
//                mu_ij = h v_ij . r_ij / (r_ij^2 + eps h^2)                                (4.1)
//
// P is the pressure relative to a constant reference (framework/sph_hydro.cpp chooses it:
// absolute, with the ambient pressure applied on the outer boundary, or gauge p - p_ambient).
// Any constant reference keeps the pair force antisymmetric, so the interior conserves
// momentum exactly and only the boundaries change it.
#include "physics/host_device.hpp"

namespace bubbly {

struct MonaghanViscosity {
  double alpha = 1.0;
  double beta = 2.0;
  double eps = 0.01;  ///< keeps mu finite when particles meet
};

/// Pi_ij (m^2/s^2 per kg/m^3, i.e. the same units as P/rho^2); zero for separating pairs.
/// rho_sum = rho_i + rho_j, c_mean = (c_i + c_j)/2. One division instead of two: this is on
/// the hot path of every approaching pair.
BUBBLY_HD inline double monaghan_viscosity(const MonaghanViscosity& av, double v_dot_r, double r2,
                                           double h, double c_mean, double rho_sum) {
  if (v_dot_r >= 0.0) return 0.0;
  const double denom = r2 + av.eps * h * h;
  const double inv = 1.0 / (denom * rho_sum);  // 1/denom = rho_sum inv, 1/rho_sum = denom inv
  const double mu = h * v_dot_r * rho_sum * inv;
  return 2.0 * mu * (av.beta * mu - av.alpha * c_mean) * denom * inv;
}

}  // namespace bubbly
