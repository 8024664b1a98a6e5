#include "framework/registry.hpp"

#include <fmt/format.h>

#include "framework/bubble_scene.hpp"
#include "framework/gas_law_keys.hpp"
#include "framework/grid_scene.hpp"
#include "framework/integrator_keys.hpp"
#include "framework/particle_simulation.hpp"
#include "framework/restart.hpp"

namespace bubbly {

namespace {

ModuleKeys run_keys() {
  ModuleKeys m{
      "run", "Every scene: what it is, how long it runs, what it writes, where it runs.", {}, {}};
  auto& k = m.keys;
  k.push_back(KeySpec::string("", "name", {}, "scene name (empty: the file name without .toml)")
                  .fallback(std::string("")));
  k.push_back(KeySpec::string("", "kind", {"sph", "bubble", "grid"},
                              "what the scene simulates: a layer of SPH particles, bubbles alone "
                              "(0D), or a layer on a 1D Lagrangian grid"));
  k.push_back(KeySpec::real("", "t_end", "s", "end time").above(0));
  k.push_back(KeySpec::real_list("", "times", "s", "snapshot times (written to snapshots.h5)")
                  .at_least(0)
                  .fallback(std::vector<double>{}));
  k.push_back(
      KeySpec::real("", "dt_out", "s", "interval of the time series (probes.csv); 0: t_end/100")
          .at_least(0)
          .fallback(0.0));
  k.push_back(KeySpec::string("", "backend", {"cpu", "cuda"},
                              "where the run executes: cpu (OpenMP threads), or cuda: the whole "
                              "coupled step of an SPH scene with bubbles (three_stage) on the "
                              "GPU, the particles resident there between output times (builds "
                              "with CUDA only; gpu/README.md lists what it supports)")
                  .fallback(std::string("cpu")));
  k.push_back(
      KeySpec::string("", "cuda_layout", {"auto", "block", "cluster", "grid"},
                      "with backend = \"cuda\", how the layer is laid out on the GPU: one thread "
                      "block (one SM); a thread-block cluster of up to 16 SMs with the hardware's "
                      "barrier between phases (at most 8192 particles); a cooperative grid over "
                      "every SM; auto: block below 256 particles, cluster up to 8192, grid above "
                      "(the same answers in each; gpu/README.md)")
          .fallback(std::string("auto")));
  k.push_back(KeySpec::integer("", "threads", "CPU threads (OpenMP)").at_least(1).fallback(1L));
  return m;
}

ModuleKeys layer_run_keys() {
  ModuleKeys m{"run.layer",
               "Every layer scene (SPH or grid): the check of its energy balance.",
               {{{"", "kind", {"sph", "grid"}}}},
               {}};
  m.keys.push_back(
      KeySpec::real("", "energy_rise_limit", "",
                    "the run stops (exit 3) when the energy (kinetic + elastic + gas + bubble "
                    "kinetic, less the ambient's work), checked at every series time, rises "
                    "above its initial value by more than this fraction of its scale "
                    "(docs/stability.md); 0: no check")
          .at_least(0)
          .fallback(1e-3));
  return m;
}

ModuleKeys sph_keys() {
  ModuleKeys m{"sph",
               "SPH hydrodynamics of a layer: wall at x = 0, free boundary at x = length.",
               {{{"", "kind", {"sph"}}}},
               {}};
  auto& k = m.keys;
  const std::string t = "sph";
  k.push_back(
      KeySpec::integer(t, "dimension", "space dimension").at_least(1).at_most(3).fallback(1L));
  k.push_back(KeySpec::real(t, "length", "m", "layer thickness").above(0));
  k.push_back(KeySpec::real(t, "spacing", "m", "initial particle spacing").above(0));
  k.push_back(KeySpec::real(t, "h_factor", "", "smoothing length h / spacing")
                  .at_least(1.0)
                  .at_most(3.0)
                  .fallback(1.3));
  k.push_back(KeySpec::string(t, "kernel", {"cubic_spline", "wendland_c2"}, "smoothing kernel")
                  .fallback(std::string("cubic_spline")));
  k.push_back(KeySpec::string(t, "density", {"continuity", "summation"},
                              "how the density that drives the dynamics is obtained")
                  .fallback(std::string("continuity")));
  k.push_back(KeySpec::string(t, "kernel_correction", {"lattice", "none"},
                              "normalise the kernel gradient by its lattice moment M1 (and the "
                              "kernel by M0), so that the wall's force is exact")
                  .fallback(std::string("lattice")));
  k.push_back(KeySpec::string(t, "time_integrator", {"predictor_corrector", "verlet"},
                              "second-order time integrator: one neighbour sweep per step, or "
                              "symplectic drift-kick-drift with two")
                  .fallback(std::string("predictor_corrector")));
  k.push_back(KeySpec::real(t, "cfl", "", "Courant number: dt = cfl h / max signal speed")
                  .above(0)
                  .at_most(1.0)
                  .fallback(0.3));
  k.push_back(KeySpec::real(t, "alpha", "", "Monaghan artificial viscosity, linear term")
                  .at_least(0)
                  .fallback(1.0));
  k.push_back(KeySpec::real(t, "beta", "", "Monaghan artificial viscosity, quadratic term")
                  .at_least(0)
                  .fallback(2.0));
  k.push_back(KeySpec::real(t, "p_initial", "Pa", "initial pressure of the layer").above(0));
  k.push_back(KeySpec::real(t, "p_ambient", "Pa", "pressure at the free boundary from t = 0")
                  .at_least(0)
                  .fallback(101325.0));
  k.push_back(KeySpec::string(t, "splitting", {"lie", "strang"},
                              "how the operators (bubbles, hydrodynamics) are composed in a step")
                  .fallback(std::string("strang")));
  k.push_back(KeySpec::string(t, "surface_pressure", {"outer", "gauge"},
                              "where the ambient pressure acts: on the outer free boundary only "
                              "(gaps that open inside the layer are voids), or on every free "
                              "surface (gauge pressure p - p_ambient throughout)")
                  .fallback(std::string("outer")));
  k.push_back(KeySpec::string(t, "left_boundary", {"wall", "free"},
                              "boundary at x = 0: rigid wall (mirror particles) or free")
                  .fallback(std::string("wall")));
  k.push_back(KeySpec::real_list(t, "probes", "",
                                 "particles recorded in probes.csv: integers are particle "
                                 "indices, numbers with a point initial positions (m)")
                  .at_least(0)
                  .typed(KeyType::number_or_list)
                  .fallback(std::vector<double>{}));
  return m;
}

ModuleKeys eos_keys() {
  ModuleKeys m{"eos",
               "Liquid equation of state (Tait, own reference state) and the closure.",
               {{{"", "kind", {"sph", "grid"}}}},
               {}};
  auto& k = m.keys;
  k.push_back(KeySpec::string("eos", "closure", {"tait", "cutoff", "two_phase", "three_stage"},
                              "tait: single-phase Tait, tension allowed; cutoff: p = p_void "
                              "where rho < rho0; two_phase: the seed's model (1); "
                              "three_stage: bubbles (IKW), then model (1), then K by inertia")
                  .fallback(std::string("tait")));
  k.push_back(KeySpec::real("eos", "p_ref", "Pa", "Tait reference pressure")
                  .at_least(0)
                  .fallback(101325.0));
  k.push_back(
      KeySpec::real("eos", "rho0", "kg/m^3", "liquid density at p_ref").above(0).fallback(1000.0));
  k.push_back(
      KeySpec::real("eos", "c0", "m/s", "liquid sound speed at p_ref").above(0).fallback(1500.0));
  k.push_back(KeySpec::real("eos", "n", "", "Tait exponent").above(1).fallback(7.0));
  return m;
}

ModuleKeys void_keys() {
  ModuleKeys m{"eos.void",
               "Pressure where the liquid would be in tension (no gas to fill it).",
               {{{"", "kind", {"sph"}}, {"eos", "closure", {"cutoff", "two_phase"}}}},
               {}};
  m.keys.push_back(KeySpec::string("eos", "p_void", {"zero", "ambient"},
                                   "pressure where rho < rho0: 0, or p_ambient (the seed's \"0\" "
                                   "read as absolute or as gauge)")
                       .fallback(std::string("zero")));
  return m;
}

ModuleKeys void_gas_keys() {
  ModuleKeys m{"eos.void_gas",
               "Pressure of stages 2 and 3 of the three-stage scheme.",
               {{{"", "kind", {"sph", "grid"}}, {"eos", "closure", {"three_stage"}}}},
               {}};
  m.keys.push_back(KeySpec::string("eos", "p_void", {"gas", "zero", "ambient"},
                                   "pressure in stages 2-3: the particle's own gas expanding "
                                   "polytropically (continuous at the switch), 0, or p_ambient")
                       .fallback(std::string("gas")));
  return m;
}

ModuleKeys bubble_keys() {
  ModuleKeys m{"bubble",
               "Bubbles carried by the liquid and the three-stage scheme for K.",
               {{{"", "kind", {"sph", "grid"}}, {"eos", "closure", {"three_stage"}}}},
               {}};
  auto& k = m.keys;
  const std::string t = "bubble";
  k.push_back(KeySpec::real(t, "K0", "", "initial gas concentration (volume fraction)")
                  .at_least(0)
                  .below(1)
                  .fallback(1e-4));
  k.push_back(KeySpec::real(t, "R0", "m", "initial bubble radius").above(0).fallback(5e-6));
  k.push_back(KeySpec::real(t, "gamma", "", "gas polytropic exponent (1: isothermal)")
                  .at_least(1)
                  .fallback(1.4));
  k.push_back(KeySpec::real(t, "Rdot0", "m/s",
                            "initial bubble wall velocity (the bubbles start at R0 in pressure "
                            "equilibrium; a velocity sets them ringing)")
                  .fallback(0.0));
  k.push_back(KeySpec::string(t, "coupling", {"frozen_density", "frozen_pressure"},
                              "what the bubble step holds fixed: the mixture density (the closed "
                              "IKW system, stable) or the medium's pressure (a looser coupling, "
                              "kept to show why not)")
                  .fallback(std::string("frozen_density")));
  k.push_back(KeySpec::real(t, "K_switch", "", "K at which stage 1 (bubbles) gives way to stage 2")
                  .above(0)
                  .below(1)
                  .fallback(0.2));
  // The wall terms of the bubble's equation (physics/bubble_wall.hpp); the seed has none.
  k.push_back(KeySpec::real(t, "p_v", "Pa", "vapour pressure (constant) beside the gas")
                  .at_least(0)
                  .fallback(0.0));
  k.push_back(KeySpec::real(t, "sigma", "N/m", "surface tension").at_least(0).fallback(0.0));
  k.push_back(KeySpec::real(t, "mu", "Pa s",
                            "liquid dynamic viscosity at the bubble wall (Rayleigh-Plesset's "
                            "4 mu R'/R)")
                  .at_least(0)
                  .fallback(0.0));
  k.push_back(KeySpec::string_list(t, "laws", gas_law_names(),
                                   "gas-phase laws added to the bubbles (physics/gas_laws.hpp); "
                                   "each has a key table of its own")
                  .fallback(std::vector<std::string>{}));
  k.push_back(KeySpec::real(t, "ring_phase", "rad",
                            "the step bound of the splitting: the fastest bubble's linearised "
                            "rate (its ringing frequency, or its growth rate in tension) times "
                            "the step stays within this (docs/stability.md); 0: no bound")
                  .at_least(0)
                  .fallback(1.0));
  return m;
}

ModuleKeys bubble_stage3_keys() {
  ModuleKeys m{"bubble.stage3",
               "Stage 3 of the three-stage scheme: K of a particle with no neighbours (SPH "
               "only: a grid's cells always have theirs).",
               {{{"", "kind", {"sph"}}, {"eos", "closure", {"three_stage"}}}},
               {}};
  auto& k = m.keys;
  const std::string t = "bubble";
  k.push_back(KeySpec::string(t, "stage3_law", {"linear", "hyperbolic"},
                              "K beyond the no-neighbour limit: dK/dt held (the seed), or "
                              "1 - K ~ 1/(t - t*) with the same initial rate")
                  .fallback(std::string("linear")));
  k.push_back(KeySpec::string(t, "stage3_rate", {"cell", "continuity"},
                              "the rate of K in stage 2 that stage 3 keeps: the expansion of the "
                              "particle's own cell between its nearest particles, or model (1)'s "
                              "continuity rate (which vanishes as the last neighbour leaves the "
                              "kernel's support)")
                  .fallback(std::string("cell")));
  k.push_back(KeySpec::real(t, "rate_window", "s",
                            "time constant over which the rate of K is filtered in stage 2 "
                            "(the rate stage 3 keeps)")
                  .above(0)
                  .fallback(1e-6));
  return m;
}

}  // namespace

double series_interval(const Scene& scene) {
  const double dt_out = scene.real("dt_out");
  return dt_out == 0.0 ? scene.real("t_end") / 100.0 : dt_out;
}

bool cuda_backend(const Scene& scene) {
  if (scene.string("backend") != "cuda") return false;
#ifndef BUBBLY_HAVE_CUDA
  scene.fail("backend",
             "this build has no CUDA backend (it needs nvcc at configure time and "
             "BUBBLY_ENABLE_CUDA=ON)");
#endif
  // A backend that would leave the whole run on the CPU is refused rather than ignored.
  if (scene.string("kind") != "sph" || scene.string("eos.closure") != "three_stage")
    scene.fail("backend",
               "the CUDA backend integrates the bubbles of SPH scenes (kind = \"sph\", "
               "eos.closure = \"three_stage\"); this scene runs on the CPU only");
  // With gas-phase laws the bubble batch alone goes to the GPU (GasPhaseOperator) and the
  // hydrodynamics stays on the CPU: the resident layer's limits are for the runs it takes.
  if (scene.strings("bubble.laws").empty()) check_resident_layer_scene(scene);
  return true;
}

void validate_run_keys(const Scene& scene) {
  cuda_backend(scene);
  const double t_end = scene.real("t_end");
  for (double t : scene.reals("times"))
    if (t > t_end)
      scene.fail("times", fmt::format("snapshot time {:g} s is beyond t_end = {:g} s", t, t_end));
  if (scene.real("dt_out") > t_end)
    scene.fail("dt_out", fmt::format("series interval {:g} s is longer than t_end = {:g} s",
                                     scene.real("dt_out"), t_end));
}

std::unique_ptr<Simulation> Registry::build(const Scene& scene, const Log& log) const {
  validate_run_keys(scene);
  const std::string kind = scene.string("kind");
  auto it = kinds_.find(kind);
  if (it == kinds_.end()) scene.fail("kind", "no builder for kind '" + kind + "'");
  return it->second(scene, log);
}

std::string Registry::keys_markdown() const {
  std::string s =
      "# Scene keys\n\n"
      "Generated from the modules' own declarations by `bubbly keys`; a test fails when this "
      "file is stale. A key is accepted only when the module that declares it is active in the "
      "scene. Keys of the top level are written before any `[table]`.\n";
  for (const auto& m : modules_) {
    s += fmt::format("\n## {}\n\n{}\nActive: {}.\n\n", m.module, m.summary, describe_when(m, true));
    s += "| key | type | unit | default | allowed | meaning |\n";
    s += "| --- | --- | --- | --- | --- | --- |\n";
    for (const auto& k : m.keys)
      s += fmt::format("| `{}` | {} | {} | {} | {} | {} |\n", k.path(), k.type_name(),
                       k.unit.empty() ? "-" : k.unit, k.default_text(),
                       k.range_text().empty() ? "-" : k.range_text(), k.meaning);
  }
  return s;
}

namespace {

/// The one-sweep predictor-corrector gains energy above this Courant number in the seed's
/// bubbly layer (docs/stability.md, "The hydrodynamic step"): a run goes on, and the energy
/// check stops it only once the gain passes its limit.
constexpr double predictor_corrector_cfl_limit = 0.4;

void warn_unstable_time_step(const Scene& scene, const Log& log) {
  const double cfl = scene.real("sph.cfl");
  if (scene.string("sph.time_integrator") == "predictor_corrector" &&
      cfl > predictor_corrector_cfl_limit)
    log.warn(
        "sph.cfl = {:g} with the predictor-corrector: above {:g} it gained energy in the seed's "
        "bubbly layer (from 0.5 slowly, at 0.85 past the energy check; docs/stability.md), "
        "where sph.time_integrator = \"verlet\" held to cfl 1",
        cfl, predictor_corrector_cfl_limit);
}

}  // namespace

Registry builtin_registry() {
  Registry r;
  r.declare(run_keys());
  r.declare(layer_run_keys());
  for (auto& m : checkpoint_module_keys()) r.declare(std::move(m));
  r.declare(sph_keys());
  r.declare(eos_keys());
  r.declare(void_keys());
  r.declare(void_gas_keys());
  r.declare(bubble_keys());
  r.declare(bubble_stage3_keys());
  for (auto& m : gas_law_module_keys()) r.declare(std::move(m));
  r.declare(integrator_module_keys());
  r.add_kind("sph", [](const Scene& scene, const Log& log) -> std::unique_ptr<Simulation> {
    warn_unstable_time_step(scene, log);
    return std::make_unique<ParticleSimulation>(scene);
  });
  register_bubble_scene(r);
  register_grid_scene(r);
  return r;
}

}  // namespace bubbly
