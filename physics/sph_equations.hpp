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
#include <cmath>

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

namespace bubbly {

/// The constants of the pair terms of one layer: the kernel's normalisation and the lattice
/// correction 1/M1 (docs/sph-formulation.md) folded into one gradient constant, computed once.
template <int D, class Kernel>
struct SphPairRule {
  double h;           ///< smoothing length, m
  double inv_h;       ///< 1/h
  double grad_const;  ///< (1/M1 or 1) norm / h^(D+1)
  double r2max;       ///< the support radius squared
  MonaghanViscosity av;

  /// grad_i W_ij for dx = x_i - x_j, r2 = |dx|^2. In 1D it needs neither the square root nor
  /// a division: dx/r is a sign.
  BUBBLY_HD void gradient(const double* dx, double r2, double* grad) const {
    if constexpr (D == 1) {
      const double r = std::fabs(dx[0]);
      grad[0] = grad_const * Kernel::shape_derivative(r * inv_h) * std::copysign(1.0, dx[0]);
    } else {
      const double r = std::sqrt(r2);
      const double f = grad_const * Kernel::shape_derivative(r * inv_h) / r;
      for (int k = 0; k < D; ++k) grad[k] = f * dx[k];
    }
  }
};

/// What a pair needs of particle i, read once per particle rather than once per pair:
/// its density, P_i/rho_i^2 and signal speed.
struct SphSelf {
  double rho, pr2, c;
};

/// sph_pair_rates (below) with the pair's kernel gradient grad already taken (rule.gradient),
/// for a caller that needs the gradient for another term of the same pair too.
template <bool Momentum, bool Continuity, int D, class Kernel>
BUBBLY_HD inline void sph_pair_rates_at(const SphPairRule<D, Kernel>& rule, const SphSelf& si,
                                        const double* dx, const double* dv, double r2,
                                        const double* grad, double mj, double rhoj, double pr2j,
                                        double cj, double* a, double& drho, double& mu_max) {
  if constexpr (Continuity) {
    double v_dot_grad = 0.0;
    for (int k = 0; k < D; ++k) v_dot_grad += dv[k] * grad[k];
    drho += mj * v_dot_grad;
  }
  if constexpr (Momentum) {
    double v_dot_r = 0.0;
    for (int k = 0; k < D; ++k) v_dot_r += dv[k] * dx[k];
    // The viscosity and the viscous mu in one branch, so that the device issues their two
    // divisions together rather than one branch's after the other's. The branch is
    // monaghan_viscosity's own test (a NaN v.r takes the viscosity), and mu_max keeps its own.
    double visc = 0.0;
    if (!(v_dot_r >= 0.0)) {
      visc = monaghan_viscosity(rule.av, v_dot_r, r2, rule.h, 0.5 * (si.c + cj), si.rho + rhoj);
      const double mu = -rule.h * v_dot_r / (r2 + rule.av.eps * rule.h * rule.h);
      if (v_dot_r < 0.0 && mu_max < mu) mu_max = mu;
    }
    const double s = -mj * (si.pr2 + pr2j + visc);
    for (int k = 0; k < D; ++k) a[k] += s * grad[k];
  }
}

/// Adds the pair (i, j) to particle i's rates: a (momentum, per component), drho
/// (continuity). dx = x_i - x_j, dv = v_i - v_j. mu_max takes the pair's viscous mu,
/// h |v_ij . r_ij| / (r^2 + eps h^2), if it approaches (the time step's viscous bound).
template <bool Momentum, bool Continuity, int D, class Kernel>
BUBBLY_HD inline void sph_pair_rates(const SphPairRule<D, Kernel>& rule, const SphSelf& si,
                                     const double* dx, const double* dv, double r2, double mj,
                                     double rhoj, double pr2j, double cj, double* a, double& drho,
                                     double& mu_max) {
  double grad[D];
  rule.gradient(dx, r2, grad);
  sph_pair_rates_at<Momentum, Continuity>(rule, si, dx, dv, r2, grad, mj, rhoj, pr2j, cj, a, drho,
                                          mu_max);
}

}  // namespace bubbly
