#pragma once
// The boundaries of an SPH layer (docs/sph-formulation.md): the rigid wall at x0 = 0 as mirror
// particles, and the ambient pressure p_a on the outer free boundary only.
//
//   mirror image of j:  x0 -> -x0, v0 -> -v0 (the other components unchanged); its pull on the
//                       layer is the wall's force.
//   outer surface:      a_i += p_a sum_j m_j (1/rho_i^2 + 1/rho_j^2) grad_i W_ij, the term a
//                       gauge pressure would add, non-zero only where the neighbourhood is
//                       one-sided; applied to the particles within the kernel's reach of the
//                       outermost one.
//   lone outermost:     a_i = -+ p_a face / m_i (face = spacing^(D-1)): a slab with p_a on its
//                       outer face and only the sealed gap behind.
#include "physics/host_device.hpp"
#include "physics/sph_equations.hpp"

namespace bubbly {

/// The mirror image of a particle in the wall x0 = 0: component k of its position and
/// velocity.
BUBBLY_HD inline double mirror_component(int k, double value) { return k == 0 ? -value : value; }

/// ambient_surface_pair (below) with the pair's kernel gradient grad already taken (the sweep's,
/// for its rates).
template <int D>
BUBBLY_HD inline void ambient_surface_pair_at(double p_ambient, double mj, double inv_rho2_i,
                                              double inv_rho2_j, const double* grad, double* a) {
  const double s = p_ambient * mj * (inv_rho2_i + inv_rho2_j);
  for (int k = 0; k < D; ++k) a[k] += s * grad[k];
}

/// Adds the ambient's outer-surface term of the pair (i, j) to particle i's acceleration a.
template <int D, class Kernel>
BUBBLY_HD inline void ambient_surface_pair(const SphPairRule<D, Kernel>& rule, double p_ambient,
                                           double mj, double inv_rho2_i, double inv_rho2_j,
                                           const double* dx, double r2, double* a) {
  double grad[D];
  rule.gradient(dx, r2, grad);
  ambient_surface_pair_at<D>(p_ambient, mj, inv_rho2_i, inv_rho2_j, grad, a);
}

/// The acceleration the ambient gives the outermost particle when it is alone: -p_a face / m
/// at the upper end (+ at the lower end, where there is no wall).
BUBBLY_HD inline double lone_surface_acceleration(double p_ambient, double face, double m,
                                                  bool at_upper_end) {
  return (at_upper_end ? -p_ambient : p_ambient) * face / m;
}

}  // namespace bubbly
