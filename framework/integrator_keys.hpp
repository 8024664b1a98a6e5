#pragma once
// The `[integrator]` table: which per-particle ODE integrator a scene with bubbles uses, its
// tolerances and step limits (design.md: `integrator`, `rtol`, `atol`). One declaration for
// every scene kind that carries bubbles (0D bubble scenes, SPH and grid layers with bubbles), and
// the helpers that turn the table into the solver layer's types, checked against the scene.
#include <span>
#include <vector>

#include "framework/scene.hpp"
#include "solvers/method.hpp"
#include "solvers/ode.hpp"

namespace bubbly {

/// The keys, active when kind = "bubble", or kind = "sph" or "grid" with eos.closure =
/// "three_stage".
ModuleKeys integrator_module_keys();

/// `integrator.integrator` as a solver method.
ode::Method integrator_from_scene(const Scene& scene);

namespace detail {
/// The absolute tolerances of `integrator.atol` for n components, checked (scene.fail): one per
/// component, or, when the list is empty (the default), rtol * scale_k; an empty list without
/// scales is refused.
std::vector<double> atol_from_scene(const Scene& scene, int n, std::span<const double> scale);
}  // namespace detail

/// `integrator.rtol` and `integrator.atol` for a system of N state components. `scale` is the
/// typical magnitude of each component (for the bubble: R0 in m and 1 m/s): an empty `atol`
/// list means atol_k = rtol * scale_k, so that rtol alone sets the accuracy asked.
template <int N>
ode::Tolerances<N> tolerances_from_scene(const Scene& scene, std::span<const double> scale = {}) {
  ode::Tolerances<N> tol;
  tol.rtol = scene.real("integrator.rtol");
  const std::vector<double> atol = detail::atol_from_scene(scene, N, scale);
  for (int k = 0; k < N; ++k) tol.atol[k] = atol[static_cast<std::size_t>(k)];
  return tol;
}

/// `integrator.h_min`, `h_max`, `max_steps`, `fixed_step`, checked against the method (rk4
/// needs a fixed step, cvode has none).
ode::StepControl step_control_from_scene(const Scene& scene);

}  // namespace bubbly
