#include "framework/integrator_keys.hpp"

#include <fmt/format.h>

#include <string>

namespace bubbly {

ModuleKeys integrator_module_keys() {
  ModuleKeys m{"integrator",
               "The per-particle bubble ODE integrator: method, tolerances, step limits "
               "(solvers/README.md).",
               {{{"", "kind", {"bubble"}}},
                {{"", "kind", {"sph", "grid"}}, {"eos", "closure", {"three_stage"}}}},
               {}};
  auto& k = m.keys;
  const std::string t = "integrator";
  std::vector<std::string> names;
  for (const auto& e : ode::method_table) names.emplace_back(e.name);
  k.push_back(KeySpec::string(t, "integrator", names,
                              "dopri5: explicit Dormand-Prince 5(4); rosenbrock: L-stable RODAS4 "
                              "with the analytic Jacobian; cvode: SUNDIALS BDF (stiff "
                              "reference); rk4: classical RK4 at fixed_step")
                  .fallback(std::string("dopri5")));
  k.push_back(KeySpec::real(t, "rtol", "", "relative tolerance of the local error")
                  .above(0)
                  .below(1)
                  .fallback(1e-8));
  k.push_back(KeySpec::real_list(t, "atol", "m, m/s",
                                 "absolute tolerance per state component (R in m, R' in m/s); "
                                 "empty: rtol * (R0, 1 m/s)")
                  .above(0)
                  .fallback(std::vector<double>{}));
  k.push_back(KeySpec::real(t, "fixed_step", "s",
                            "> 0: equal steps of at most this size without error control "
                            "(required by rk4; not offered by cvode); 0: adaptive")
                  .at_least(0)
                  .fallback(0.0));
  k.push_back(KeySpec::real(t, "h_min", "s",
                            "smallest step before a bubble is flagged failed (0: round-off of t)")
                  .at_least(0)
                  .fallback(0.0));
  k.push_back(
      KeySpec::real(t, "h_max", "s", "largest step (0: unbounded)").at_least(0).fallback(0.0));
  k.push_back(KeySpec::integer(t, "max_steps",
                               "step attempts per bubble and integrator call (an output interval "
                               "of a bubble scene, a bubble substep of an SPH scene) before it is "
                               "flagged failed")
                  .at_least(1)
                  .fallback(500000L));
  return m;
}

ode::Method integrator_from_scene(const Scene& scene) {
  const std::string name = scene.string("integrator.integrator");
  const auto method = ode::find_method(name);
  if (!method)
    scene.fail("integrator.integrator", fmt::format("unknown integrator '{}' (expected one of: {})",
                                                    name, ode::method_names()));
  return *method;
}

namespace detail {

std::vector<double> atol_from_scene(const Scene& scene, int n, std::span<const double> scale) {
  std::vector<double> atol = scene.reals("integrator.atol");
  const auto count = static_cast<std::size_t>(n);
  if (atol.empty()) {
    if (scale.size() != count)
      scene.fail("integrator.atol",
                 fmt::format("give one absolute tolerance per state component ({})", n));
    const double rtol = scene.real("integrator.rtol");
    for (double s : scale) atol.push_back(rtol * s);
    return atol;
  }
  if (atol.size() != count)
    scene.fail("integrator.atol",
               fmt::format("expected {} entries (one per state component: R in m, R' in m/s{}), "
                           "got {}",
                           n, n > 2 ? ", then the gas-phase states" : "", atol.size()));
  return atol;
}

}  // namespace detail

ode::StepControl step_control_from_scene(const Scene& scene) {
  ode::StepControl c;
  c.h_min = scene.real("integrator.h_min");
  c.h_max = scene.real("integrator.h_max");
  c.max_steps = scene.integer("integrator.max_steps");
  c.fixed_step = scene.real("integrator.fixed_step");
  const ode::Method method = integrator_from_scene(scene);
  if (method == ode::Method::rk4 && c.fixed_step <= 0.0)
    scene.fail("integrator.fixed_step", "rk4 takes fixed steps: give integrator.fixed_step > 0");
  if (method == ode::Method::cvode && c.fixed_step > 0.0)
    scene.fail("integrator.fixed_step", "cvode has no fixed-step mode: leave it at 0");
  if (c.h_max > 0.0 && c.h_min > c.h_max)
    scene.fail("integrator.h_min",
               fmt::format("h_min = {:g} s is larger than h_max = {:g} s", c.h_min, c.h_max));
  return c;
}

}  // namespace bubbly
