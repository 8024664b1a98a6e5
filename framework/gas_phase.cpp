#include "framework/gas_phase.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <numbers>

#include "framework/closures.hpp"
#include "framework/errors.hpp"
#include "framework/gas_law_keys.hpp"
#include "framework/integrator_keys.hpp"
#include "framework/ode_records.hpp"
#include "framework/registry.hpp"
#include "physics/rayleigh.hpp"
#include "solvers/batch.hpp"
#ifdef BUBBLY_HAVE_CUDA
#include "gpu/ode_batch.hpp"
#endif

namespace bubbly {

double void_pressure_from_scene(const Scene& scene) {
  const std::string v = scene.string("eos.p_void");
  return v == "ambient" ? scene.real("sph.p_ambient") : 0.0;
}

GasPhaseSettings GasPhaseSettings::from_scene(const Scene& scene, const std::string& layer) {
  GasPhaseSettings s;
  const Tait t = tait_from_scene(scene);
  s.ikw.liquid = {t.p_ref, t.rho0, t.c0, t.n};
  s.ikw.p1 = scene.real(layer + ".p_initial");
  s.ikw.K0 = scene.real("bubble.K0");
  s.ikw.R0 = scene.real("bubble.R0");
  s.ikw.gamma = scene.real("bubble.gamma");
  s.ikw.wall = {scene.real("bubble.p_v"), scene.real("bubble.sigma"), scene.real("bubble.mu")};
  if (!(equilibrium_gas_pressure(s.ikw.wall, s.ikw.p1, s.ikw.R0) > 0.0))
    scene.fail("bubble.p_v",
               fmt::format("the bubbles cannot be in equilibrium at t = 0: p_initial + 2 sigma/R0 "
                           "- p_v = {:g} Pa is not positive",
                           equilibrium_gas_pressure(s.ikw.wall, s.ikw.p1, s.ikw.R0)));
  s.laws = scene.strings("bubble.laws");
  s.law_parameters = gas_law_parameters_from_scene(scene);
  s.p_ambient = scene.real(layer + ".p_ambient");
  s.K_switch = scene.real("bubble.K_switch");
  s.Rdot0 = scene.real("bubble.Rdot0");
  s.ring_phase = scene.real("bubble.ring_phase");
  s.frozen_pressure = scene.string("bubble.coupling") == "frozen_pressure";
  const std::string v = scene.string("eos.p_void");
  s.p_void = v == "gas"       ? VoidPressure::gas
             : v == "ambient" ? VoidPressure::ambient
                              : VoidPressure::zero;
  if (scene.is_active("bubble.stage3")) {  // a grid's cells never lose their neighbours
    s.hyperbolic = scene.string("bubble.stage3_law") == "hyperbolic";
    s.continuity_rate = scene.string("bubble.stage3_rate") == "continuity";
    s.rate_window = scene.real("bubble.rate_window");
    s.wall = scene.string("sph.left_boundary") == "wall";
  }
  s.method = integrator_from_scene(scene);
  BubbleMedium system;
  try {
    system = s.system(ikw_initial_density(s.ikw));
  } catch (const std::invalid_argument& e) {
    scene.fail("bubble.laws", e.what());
  }
  // R in m, R' in m/s, the laws' states in their own units and magnitudes.
  std::vector<double> scale(static_cast<std::size_t>(state_size(system)));
  std::visit([&](const auto& sys) { sys.scales(scale.data()); }, system);
  s.rtol = scene.real("integrator.rtol");
  s.atol = detail::atol_from_scene(scene, state_size(system), scale);
  if (!s.laws.empty() && s.frozen_pressure)
    scene.fail("bubble.coupling",
               "frozen_pressure integrates a plain Rayleigh bubble, without the gas laws of "
               "bubble.laws; use frozen_density");
  s.control = step_control_from_scene(scene);
  s.threads = static_cast<int>(scene.integer("threads"));
  s.cuda = cuda_backend(scene);
  if (s.cuda && !ode::method_entry(s.method).device_safe)
    scene.fail("integrator.integrator",
               fmt::format("{} runs on the CPU only: with backend = \"cuda\" use one of the "
                           "integrators that run on the GPU (dopri5, rosenbrock, rk4)",
                           ode::method_name(s.method)));
  if (s.cuda && s.frozen_pressure)
    scene.fail("bubble.coupling",
               "frozen_pressure runs on the CPU only (backend = \"cpu\"); the CUDA backend "
               "integrates the frozen-density systems");
  return s;
}

BubbleMedium GasPhaseSettings::system(double rho) const {
  return make_bubble_medium(laws, ikw, law_parameters, rho);
}

std::vector<StateInfo> GasPhaseSettings::law_states() const {
  if (laws.empty()) return {};
  return state_fields(system(ikw_initial_density(ikw)));
}

std::vector<FieldUse> law_state_fields(const GasPhaseSettings& s, Access access) {
  std::vector<FieldUse> out;
  for (const StateInfo& f : s.law_states())
    out.push_back({{f.name, f.unit, 1, true, f.meaning}, access});
  return out;
}

std::vector<double*> law_state_data(const GasPhaseSettings& s, ParticleStore& store) {
  std::vector<double*> out;
  for (const StateInfo& f : s.law_states()) out.push_back(store.data(f.name));
  return out;
}

void initial_bubble_states(const BubbleMedium& system, const GasPhaseSettings& s, std::size_t n,
                           double* R, double* Rdot, const std::vector<double*>& states) {
  std::visit(
      [&]<class S>(const S& sys) {
        double y[S::size];
        sys.initial_state(s.ikw.R0, s.Rdot0, y);
        for (std::size_t i = 0; i < n; ++i) {
          R[i] = y[0];
          Rdot[i] = y[1];
          for (int k = 2; k < S::size; ++k) states[static_cast<std::size_t>(k - 2)][i] = y[k];
        }
      },
      system);
}

// --- ThreeStageClosure -----------------------------------------------------------------------

ThreeStageClosure::ThreeStageClosure(const GasPhaseSettings& s)
    : s_(s), system_(s.system(ikw_initial_density(s.ikw))) {
  const double rho1 = ikw_initial_density(s.ikw);
  law_.medium = core_of(system_);
  // The gas law of the bubbles, as the laws left it (an effective exponent, say).
  law_.void_gas = {law_.medium.gas.p_g0, s.ikw.K0, rho1, law_.medium.gas.gamma};
  law_.p_void = s.p_void;
  law_.p_ambient = s.p_ambient;
  bubbles_per_mass_ = s.ikw.K0 / (rho1 * 4.0 / 3.0 * std::numbers::pi * std::pow(s.ikw.R0, 3));
}

namespace {
/// f(system, y) with y element i's whole bubble state: R, R' and the laws' states.
template <class Fn>
double with_bubble_state(const BubbleMedium& system, const double* R, const double* Rdot,
                         const std::vector<double*>& states, std::size_t i, Fn f) {
  return std::visit(
      [&]<class S>(const S& sys) {
        double y[S::size];
        y[0] = R[i];
        y[1] = Rdot[i];
        for (int k = 2; k < S::size; ++k) y[k] = states[static_cast<std::size_t>(k - 2)][i];
        return f(sys, y);
      },
      system);
}
}  // namespace

double ThreeStageClosure::gas_pressure(std::size_t i) const {
  return with_bubble_state(system_, R_, Rdot_, states_, i,
                           [](const auto& sys, const double* y) { return sys.gas_pressure(y); });
}

double ThreeStageClosure::gas_content(std::size_t i) const {
  return with_bubble_state(system_, R_, Rdot_, states_, i,
                           [](const auto& sys, const double* y) { return sys.gas_content(y); });
}

std::vector<FieldUse> ThreeStageClosure::fields() const {
  std::vector<FieldUse> uses{
      {{"rho", "kg/m^3", 1, true, "mixture density"}, Access::read},
      {{"m", "kg", 1, true, "particle mass"}, Access::read},
      {{"R", "m", 1, true, "bubble radius"}, Access::read},
      {{"Rdot", "m/s", 1, true, "bubble wall velocity"}, Access::read},
      {{"stage", "", 1, true, "stage of the gas-concentration scheme (1, 2, 3)"}, Access::read},
      {{"p", "Pa", 1, true, "pressure of the medium (absolute)"}, Access::write},
      {{"c", "m/s", 1, false, "signal speed (frozen sound speed c_l / (1 - K))"}, Access::write},
      {{"K", "", 1, true, "gas concentration (volume fraction), the particle's own value"},
       Access::write},
      {{"p_gas", "Pa", 1, true, "gas pressure in the bubbles"}, Access::write}};
  for (auto& f : law_state_fields(s_, Access::read)) uses.push_back(std::move(f));
  return uses;
}

void ThreeStageClosure::bind(ParticleStore& store) {
  states_ = law_state_data(s_, store);
  n_ = store.size();
  rho_ = store.data("rho");
  m_ = store.data("m");
  R_ = store.data("R");
  Rdot_ = store.data("Rdot");
  stage_ = store.data("stage");
  p_ = store.data("p");
  c_ = store.data("c");
  K_ = store.data("K");
  p_gas_ = store.data("p_gas");
}

void ThreeStageClosure::evaluate_one(std::size_t i) {
  // A law that moved gas in or out of the bubbles left the particle with its own amount (the
  // laws stop at the switch to stage 2).
  const double content = states_.empty() ? 1.0 : gas_content(i);
  const ThreeStagePoint q =
      three_stage_point(law_, stage_[i], rho_[i], R_[i], p_[i], K_[i], content);
  K_[i] = q.K;
  p_[i] = q.p;
  c_[i] = q.c;
  p_gas_[i] = !states_.empty() && stage_[i] == stage_bubbly ? gas_pressure(i) : q.p_gas;
}

void ThreeStageClosure::evaluate(std::size_t n) {
  for (std::size_t i = 0; i < n; ++i) evaluate_one(i);
}

double ThreeStageClosure::equilibrium_density(double) const { return ikw_initial_density(s_.ikw); }

double ThreeStageClosure::specific_energy(std::size_t i, double p_out) const {
  // Liquid elastic energy of the liquid phase (absolute pressure) plus the work of the
  // outside pressure on the mixture's volume 1/rho; the gas has its own term (sums()).
  // In stage 3 K follows its own law and no longer tells the liquid's density (rho is frozen
  // with no neighbours; rho/(1 - K) would grow without bound as K -> 1): the liquid is at the
  // particle's pressure, as in stage 2.
  const Tait& t = law_.medium.tait;
  const double rho_l = stage_[i] != stage_lone          ? rho_[i] / (1.0 - K_[i])
                       : s_.p_void == VoidPressure::gas ? tait_density(t, p_[i])
                                                        : t.rho0;
  return tait_specific_energy(t, rho_l, 0.0) + p_out * (1.0 / rho_[i] - 1.0 / t.rho0);
}

void ThreeStageClosure::sums(Sums& out) const {
  double gas = 0.0, bubbles = 0.0;
  const double g1 = law_.medium.gas.gamma - 1.0;
  for (std::size_t i = 0; i < n_; ++i) {
    // Internal energy of a polytropic gas, p V / (gamma - 1), with V = K / rho per unit mass.
    gas += m_[i] * K_[i] / rho_[i] * p_gas_[i] / g1;
    if (stage_[i] == stage_bubbly) {
      const double rho_l = rho_[i] / (1.0 - K_[i]);
      const double R = R_[i];
      bubbles += m_[i] * bubbles_per_mass_ * 2.0 * std::numbers::pi * rho_l * R * R * R * Rdot_[i] *
                 Rdot_[i];
    }
  }
  out.emplace_back("E_gas", gas);
  out.emplace_back("E_bubble_kinetic", bubbles);
}

// --- GasPhaseOperator ------------------------------------------------------------------------

GasPhaseOperator::GasPhaseOperator(const GasPhaseSettings& s, ThreeStageClosure& closure,
                                   SphOperator& sph)
    : s_(s), closure_(closure), sph_(sph) {
  // backend = "cuda" with gas-phase laws: the bubble batch on the GPU, the rest here (without
  // laws the whole step is resident on the GPU: framework/resident_layer.hpp).
  if (s_.cuda && !s_.laws.empty()) bubbles_.use_device();
}

GasPhaseOperator::~GasPhaseOperator() = default;

std::vector<FieldUse> GasPhaseOperator::fields() const {
  std::vector<FieldUse> uses{
      {{"rho", "kg/m^3", 1, true, "mixture density"}, Access::read},
      {{"p", "Pa", 1, true, "pressure of the medium (absolute)"}, Access::read},
      {{"x", "m", 1, true, "position", true}, Access::read},
      {{"v", "m/s", 1, true, "velocity", true}, Access::read},
      {{"R", "m", 1, true, "bubble radius"}, Access::write},
      {{"Rdot", "m/s", 1, true, "bubble wall velocity"}, Access::write},
      {{"stage", "", 1, true, "stage of the gas-concentration scheme (1, 2, 3)"}, Access::write},
      {{"K", "", 1, true, "gas concentration (volume fraction), the particle's own value"},
       Access::write},
      {{"K_interp", "", 1, true, "SPH interpolant of K (seed eq. 5)"}, Access::write},
      {{"K3", "", 1, false, "K when stage 3 began"}, Access::write},
      {{"t3", "s", 1, false, "time stage 3 began"}, Access::write},
      {{"Kdot", "1/s", 1, false,
        "rate of K (stage 2: continuity rate, filtered if stage3_rate = filtered; frozen in 3)"},
       Access::write},
      {{"h_bubble", "s", 1, false, "the bubble integrator's next step"}, Access::write}};
  for (auto& f : law_state_fields(s_, Access::write)) uses.push_back(std::move(f));
  return uses;
}

void GasPhaseOperator::bind(ParticleStore& store) {
  states_ = law_state_data(s_, store);
  n_ = store.size();
  rho_ = store.data("rho");
  p_ = store.data("p");
  x_ = store.data("x");
  v_ = store.data("v");
  R_ = store.data("R");
  Rdot_ = store.data("Rdot");
  stage_ = store.data("stage");
  K_ = store.data("K");
  K_interp_ = store.data("K_interp");
  K3_ = store.data("K3");
  t3_ = store.data("t3");
  Kdot_ = store.data("Kdot");
  h_ = store.data("h_bubble");
}

void GasPhaseOperator::initialise(double t0) {
  // A scene that starts above K_switch starts in stage 2: there are no bubbles to speak of.
  const double first = s_.ikw.K0 > s_.K_switch ? stage_foam : stage_bubbly;
  initial_bubble_states(closure_.system(), s_, n_, R_, Rdot_, states_);
  for (std::size_t i = 0; i < n_; ++i) {
    stage_[i] = first;
    K_[i] = s_.ikw.K0;
    K3_[i] = t3_[i] = Kdot_[i] = h_[i] = 0.0;
  }
  entered_foam_.assign(n_, first == stage_foam ? 1 : 0);
  t_last_ = t0;
}

ode::Stats BubbleBatch::advance(const GasPhaseSettings& s, const BubbleMedium& medium,
                                std::size_t n, const Fields& f, double t, double dt) {
  // Each stage-1 element's closed system (R, R', the laws' states) with rho frozen at its
  // value now, over the whole step, sub-stepping on its own (model.md §2).
  batch_.clear();
  // K0 = 0: no bubbles per unit mass, so no radius to follow. Integrating one anyway would
  // grow a bubble of no volume without bound in tension (nothing relaxes it) and stop the run
  // at its collapse (docs/stability.md); R stays R0 and K stays 0.
  if (!(s.ikw.K0 > 0.0)) return {};
  for (std::size_t i = 0; i < n; ++i)
    if (f.stage[i] == stage_bubbly) batch_.push_back(i);
  const long m = static_cast<long>(batch_.size());
  if (m == 0) return {};
  const std::size_t components = 2 + f.states.size();
  y_.resize(components * batch_.size());
  hb_.resize(batch_.size());
  status_.resize(batch_.size());
  for (long k = 0; k < m; ++k) {
    const auto kk = static_cast<std::size_t>(k);
    const std::size_t i = batch_[kk];
    y_[kk] = f.R[i];
    y_[static_cast<std::size_t>(m) + kk] = f.Rdot[i];
    for (std::size_t c = 0; c < f.states.size(); ++c)
      y_[(2 + c) * static_cast<std::size_t>(m) + kk] = f.states[c][i];
    hb_[kk] = f.h[i];
  }
  const ode::BatchArrays arrays{y_.data(), 0, hb_.data(), status_.data()};
  const ode::BatchResult r = integrate(s, medium, f, m, t, t + dt, arrays);
  if (!r.ok()) {
    const ode::Failure& fail = r.failures.front();
    throw RunFailure({static_cast<long>(batch_[static_cast<std::size_t>(fail.index)]), fail.t, "R",
                      std::string("bubble integrator: ") + ode::status_text(fail.status) +
                          (fail.detail.empty() ? "" : " (" + fail.detail + ")")});
  }
  for (long k = 0; k < m; ++k) {
    const auto kk = static_cast<std::size_t>(k);
    const std::size_t i = batch_[kk];
    f.R[i] = y_[kk];
    f.Rdot[i] = y_[static_cast<std::size_t>(m) + kk];
    for (std::size_t c = 0; c < f.states.size(); ++c)
      f.states[c][i] = y_[(2 + c) * static_cast<std::size_t>(m) + kk];
    f.h[i] = hb_[kk];
  }
  return r.stats;
}

double BubbleBatch::stable_step(const GasPhaseSettings& s, const IkwParticleSystem& medium,
                                std::size_t n, const Fields& f) {
  // The split step holds R fixed while the liquid moves and rho fixed while the bubble rings:
  // a step long against the ringing period pumps energy between the two (docs/stability.md:
  // the seed's bubbles at 150 atm grow the layer's energy from cfl 0.85, omega dt = 1.8).
  double rate = 0.0;
  if (s.ring_phase > 0.0 && s.ikw.K0 > 0.0)
    for (std::size_t i = 0; i < n; ++i) {
      if (f.stage[i] != stage_bubbly) continue;
      rate = std::max(rate, bubble_ring_rate(medium.at_density(f.rho[i]), f.R[i], f.Rdot[i]));
    }
  return rate > 0.0 && std::isfinite(rate) ? s.ring_phase / rate
                                           : std::numeric_limits<double>::infinity();
}

double GasPhaseOperator::stable_step() const {
  return BubbleBatch::stable_step(s_, closure_.medium(), n_,
                                  {rho_, p_, K_, stage_, R_, Rdot_, h_, states_});
}

void GasPhaseOperator::advance(double t, double dt) {
  stats_ += bubbles_.advance(s_, closure_.system(), n_,
                             {rho_, p_, K_, stage_, R_, Rdot_, h_, states_}, t, dt);
  // Stage 3: K by its law, exactly (not integrated), from the moment the stage began.
  for (std::size_t i = 0; i < n_; ++i)
    if (stage_[i] == stage_lone) {
      K_[i] = stage3_concentration(s_.hyperbolic, K3_[i], Kdot_[i], t + dt - t3_[i], s_.k_cap);
    }
}

// The particles' order by position (the next sort starts from it, and ties keep it), the
// unfiltered rates, who entered stage 2 this step, the time of the last step, the counters and
// the stage changes so far. The bubble batch's buffers are refilled from the fields every step.
void GasPhaseOperator::save(CheckpointWriter& out) const {
  out.real("t_last", t_last_);
  out.integers("order", order_);
  out.reals("rate", rate_);
  out.integers("entered_foam", entered_foam_);
  save_stats(out, stats_);
  save_rows(out, stages_);
}

void GasPhaseOperator::take_step_state(double t, const int* order, const int* entered,
                                       const double* rate) {
  t_last_ = t;
  entered_foam_.assign(entered, entered + n_);
  // As on the CPU, the order and the rates exist from the first stage-2 particle on.
  order_.clear();
  rate_.clear();
  if (!order) return;
  order_.assign(order, order + n_);
  rate_.assign(rate, rate + n_);
}

void GasPhaseOperator::restore(const CheckpointReader& in) {
  t_last_ = in.real("t_last");
  // Empty until the first stage-2 particle; then a permutation of the particles.
  order_ = in.integers_as<std::size_t>("order", 0, static_cast<std::int64_t>(n_) - 1);
  if (!order_.empty()) {
    std::vector<char> seen(n_, 0);
    if (order_.size() != n_) in.fail("order", "not an ordering of this scene's particles");
    for (std::size_t i : order_) {
      if (seen[i]) in.fail("order", "not an ordering of this scene's particles");
      seen[i] = 1;
    }
  }
  rate_ = in.reals("rate");
  if (!rate_.empty() && rate_.size() != n_) in.fail("rate", "not one rate per particle");
  entered_foam_ = in.integers_as<char>("entered_foam", 0, 1, n_);
  stats_ = restore_stats(in);
  restore_rows(in, stages_);
}

void GasPhaseOperator::counters(Sums& out) const {
  out.emplace_back("bubble_steps", static_cast<double>(stats_.steps));
  out.emplace_back("bubble_rejected", static_cast<double>(stats_.rejected));
  out.emplace_back("bubble_rhs_evals", static_cast<double>(stats_.rhs_evals));
  out.emplace_back("bubble_jac_evals", static_cast<double>(stats_.jac_evals));
  out.emplace_back("bubble_lu_decompositions", static_cast<double>(stats_.lu_decompositions));
}

ode::BatchResult BubbleBatch::integrate(const GasPhaseSettings& s, const BubbleMedium& medium,
                                        const Fields& f, long m, double t0, double t1,
                                        const ode::BatchArrays& arrays) {
  auto element = [&](long k) { return batch_[static_cast<std::size_t>(k)]; };
#ifdef BUBBLY_HAVE_CUDA
  if (gpu_) {
    // The kernel builds each system from the medium and its density.
    rho_batch_.resize(batch_.size());
    for (long k = 0; k < m; ++k) rho_batch_[static_cast<std::size_t>(k)] = f.rho[element(k)];
    return gpu_->integrate(s.method, medium, rho_batch_.data(), m, t0, t1, arrays, s.rtol,
                           s.atol.data(), s.control);
  }
#endif
  return std::visit(
      [&]<class S>(const S& sys) {
        ode::Tolerances<S::size> tol;
        tol.rtol = s.rtol;
        for (int k = 0; k < S::size; ++k) tol.atol[k] = s.atol[static_cast<std::size_t>(k)];
        // frozen_pressure: the bubble sees the medium's pressure of the last step as a
        // constant far-field pressure (a plain Rayleigh bubble), the looser coupling kept as
        // the counter-example of docs/gas-concentration.md (refused with laws).
        if constexpr (S::size == 2) {
          if (s.frozen_pressure) {
            const IkwParticleSystem& core = core_of(sys);
            return ode::integrate_batch(
                s.method,
                [&](long k) {
                  const std::size_t i = element(k);
                  RayleighSystem b{core.gas, 0.0, f.rho[i] / (1.0 - f.K[i]), {}};
                  b.far.p_inf = f.p[i];
                  return b;
                },
                m, t0, t1, arrays, tol, s.control, s.threads);
          }
        }
        // frozen_density: the closed system of model.md §2, the liquid around the bubble
        // compressed as it grows; its gas pressure taken about the step's first radius.
        return ode::integrate_batch(
            s.method,
            [&](long k) {
              const std::size_t i = element(k);
              return sys.at_density(f.rho[i]).about(f.R[i]);
            },
            m, t0, t1, arrays, tol, s.control, s.threads);
      },
      medium);
}

BubbleBatch::BubbleBatch() = default;
BubbleBatch::~BubbleBatch() = default;
BubbleBatch::BubbleBatch(BubbleBatch&&) noexcept = default;

void BubbleBatch::use_device() {
#ifdef BUBBLY_HAVE_CUDA
  try {
    gpu_ = std::make_unique<gpu::GpuBubbleBatch>();
  } catch (const std::runtime_error& e) {
    throw std::runtime_error(std::string("backend = \"cuda\": ") + e.what());
  }
#else
  throw std::runtime_error("backend = \"cuda\": this build has no CUDA backend");
#endif
}

void GasPhaseOperator::switch_stage(std::size_t i, double to, double t) {
  const double from = stage_[i], K_before = K_[i], p_before = p_[i];
  stage_[i] = to;
  if (to == stage_lone) {
    K3_[i] = K_[i];
    t3_[i] = t;
  }
  if (to == stage_foam) entered_foam_[i] = 1;
  closure_.evaluate_one(i);
  record_stage_change({t, static_cast<long>(i), from, to, K_before, K_[i], p_before, p_[i]});
}

void GasPhaseOperator::record_stage_change(const StageChange& c) {
  stages_.rows.push_back(fmt::format("{:.10e},{},{:.0f},{:.0f},{:.10e},{:.10e},{:.10e},{:.10e}",
                                     c.t, c.particle, c.from, c.to, c.K_before, c.K_after,
                                     c.p_before, c.p_after));
}

void GasPhaseOperator::cell_rates() {
  // Particles rarely overtake one another: insertion sort of last step's order is O(n).
  if (order_.size() != n_) {
    order_.resize(n_);
    for (std::size_t i = 0; i < n_; ++i) order_[i] = i;
  }
  for (std::size_t k = 1; k < n_; ++k) {
    const std::size_t i = order_[k];
    std::size_t j = k;
    for (; j > 0 && x_[order_[j - 1]] > x_[i]; --j) order_[j] = order_[j - 1];
    order_[j] = i;
  }
  rate_.resize(n_);
  for (std::size_t k = 0; k < n_; ++k) {
    const std::size_t i = order_[k];
    if (stage_[i] != stage_foam) continue;
    const std::size_t lo = k > 0 ? order_[k - 1] : i, hi = k + 1 < n_ ? order_[k + 1] : i;
    rate_[i] = cell_rate_between(K_[i], x_[i], v_[i], k > 0, x_[lo], v_[lo], k + 1 < n_, x_[hi],
                                 v_[hi], s_.wall);
  }
}

void GasPhaseOperator::finish_step(double t) {
  const double dt = t - t_last_;
  t_last_ = t;
  closure_.evaluate(n_);  // K and p at the end of the step
  const int* neighbours = sph_.neighbour_counts();
  const double* drho = sph_.density_rate();
  const double rho0 = closure_.medium().tait.rho0;
  // The rate K would be frozen at is filtered over a fixed physical time: a one-step
  // difference is noisy, and the rate must not depend on the step (docs/gas-concentration.md).
  const double weight = rate_filter_weight(dt, s_.rate_window);
  for (std::size_t i = 0; i < n_; ++i)
    if (leaves_bubbles(stage_[i], K_[i], s_.K_switch)) switch_stage(i, stage_foam, t);
  bool foam = false;
  for (std::size_t i = 0; i < n_ && !foam; ++i) foam = stage_[i] == stage_foam;
  if (foam && !s_.continuity_rate) cell_rates();
  for (std::size_t i = 0; i < n_; ++i) {
    const double stage = stage_[i];
    if (stage == stage_foam) {
      const double rate =
          s_.continuity_rate ? continuity_concentration_rate(rho_[i], drho[i], rho0) : rate_[i];
      // Filtered from the step the particle entered stage 2, starting from its first value.
      Kdot_[i] = filtered_rate(Kdot_[i], rate, weight, entered_foam_[i] != 0);
      entered_foam_[i] = 0;
    }
    // Stage 3 when the last neighbour has gone; back to 2 when a lone particle meets others.
    const double next = neighbour_stage(stage, neighbours[i], K_[i]);
    if (next != stage) switch_stage(i, next, t);
  }
}

void GasPhaseOperator::synchronise() { closure_.evaluate(n_); }

// --- TwoPhaseClosure ---------------------------------------------------------------------------

std::vector<FieldUse> TwoPhaseClosure::fields() const {
  return {{{"rho", "kg/m^3", 1, true, "mixture density"}, Access::read},
          {{"p", "Pa", 1, true, "pressure of the medium (absolute)"}, Access::write},
          {{"c", "m/s", 1, false, "signal speed"}, Access::write},
          {{"K", "", 1, true, "gas concentration, model (1)"}, Access::write}};
}

void TwoPhaseClosure::bind(ParticleStore& store) {
  rho_ = store.data("rho");
  p_ = store.data("p");
  c_ = store.data("c");
  K_ = store.data("K");
}

void TwoPhaseClosure::evaluate(std::size_t n) {
  for (std::size_t i = 0; i < n; ++i) {
    const double rho = rho_[i];
    K_[i] = model1_concentration(rho, tait_.rho0);
    if (K_[i] > 0.0) {
      p_[i] = p_void_;
      c_[i] = tait_.c0 / (1.0 - K_[i]);
    } else {
      const TaitState l = tait_state(tait_, rho);
      p_[i] = l.p;
      c_[i] = l.c;
    }
  }
}

double TwoPhaseClosure::specific_energy(std::size_t i, double p_out) const {
  const double r = rho_[i];
  if (r >= tait_.rho0) return tait_specific_energy(tait_, r, p_out);
  return (p_void_ - p_out) * (1.0 / tait_.rho0 - 1.0 / r);
}

// --- ConcentrationInterpolant ------------------------------------------------------------------

std::vector<FieldUse> ConcentrationInterpolant::fields() const {
  return {{{"K", "", 1, true, "gas concentration"}, Access::read},
          {{"K_interp", "", 1, true, "SPH interpolant of K (seed eq. 5)"}, Access::write}};
}

void ConcentrationInterpolant::bind(ParticleStore& store) {
  K_ = store.data("K");
  K_interp_ = store.data("K_interp");
}

void ConcentrationInterpolant::after_synchronise() { sph_.interpolate(K_, K_interp_); }

}  // namespace bubbly
