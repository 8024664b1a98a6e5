#include "framework/resident_layer.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <numeric>
#include <optional>
#include <stdexcept>
#include <string>
#include <type_traits>
#include <utility>
#include <vector>

#include "framework/errors.hpp"
#include "framework/particle_simulation.hpp"
#include "gpu/layer_phases.hpp"
#include "physics/kernels.hpp"
#include "solvers/dopri5.hpp"
#include "solvers/rk4.hpp"
#include "solvers/rosenbrock.hpp"
#ifdef BUBBLY_HAVE_CUDA
#include "gpu/layer_resident.hpp"
#endif

namespace bubbly {

void check_resident_layer_scene(const Scene& scene) {
  auto require = [&](const std::string& key, const std::string& value, const std::string& why) {
    const std::string v = scene.string(key);
    if (v != value)
      scene.fail(key, fmt::format("{} = \"{}\" is not supported with backend = \"cuda\" (the "
                                  "resident layer {}); use \"{}\" or backend = \"cpu\"",
                                  key, v, why, value));
  };
  require("sph.density", "continuity", "integrates the continuity equation");
  require("sph.left_boundary", "wall", "has the mirror wall at x = 0");
  require("sph.kernel", "cubic_spline", "is built for the cubic spline");
  if (scene.string("eos.closure") != "three_stage")
    scene.fail("eos.closure", fmt::format("eos.closure = \"{}\" is not supported with backend = "
                                          "\"cuda\" (the resident layer carries the three-stage "
                                          "scheme only); use backend = \"cpu\"",
                                          scene.string("eos.closure")));
  require("bubble.coupling", "frozen_density", "integrates the rho-frozen particle system");
  if (!scene.strings("bubble.laws").empty())
    scene.fail("bubble.laws",
               "the resident layer carries the (R, R') bubble only: with gas-phase "
               "laws, backend = \"cuda\" integrates the bubbles on the GPU and the "
               "hydrodynamics on the CPU");
}

struct ResidentLayer::Engine {
  virtual ~Engine() = default;
  virtual void run_to(double target, double t_stop, long max_steps, const StepRule& rule,
                      Clock& clock) = 0;
  virtual void synchronise() = 0;
  /// Stepper::continue_to: the arguments of the next run_to, for the next synchronise().
  virtual void continue_to(double target, double t_stop, long max_steps, const StepRule& rule) = 0;
  /// The device's launch and phase times (ResidentLayer::counters).
  virtual void counters(Sums& out) const = 0;
  /// Tests: entries k and k + 1 of the emulation's order by (cell, index) swapped.
  virtual void break_cell_order(long k) = 0;
  /// Tests: the emulation's first stage-2 particle in the order by x swapped with the next.
  virtual void break_position_order() = 0;
  double seconds = 0.0;
  unsigned long long launches = 0;       ///< the device's run_to launches (not the emulation's)
  unsigned long long host_barriers = 0;  ///< the emulation's (gpu::HostExec::barriers)
  /// The emulation's bubble critical path (gpu::HostExec::critical_rhs, bubble_phases).
  unsigned long long host_critical_rhs = 0, host_bubble_phases = 0;
  /// The same for the foam's closures (gpu::HostExec::critical_foam, foam_phases).
  unsigned long long host_critical_foam = 0, host_foam_phases = 0;
};

namespace {

#ifdef BUBBLY_HAVE_CUDA
/// The device of a kernel type the device layer is not built for: never made.
struct NoDevice {
  void upload(int, const gpu::LayerArrays&) {}
  void upload_scalars(int, const gpu::LayerScalars&) {}
  void run_to(ode::Method, double, double, long, const StepRule&) {}
  void download(int, gpu::LayerArrays&, bool, std::vector<gpu::StageEvent>&) {}
  void synchronise(bool) {}
  void synchronise_then_launch(bool, ode::Method, double, double, long, const StepRule&) {}
  void take_fields(gpu::LayerArrays&) {}
  void finish_run() {}
  double last_run_seconds() const { return 0.0; }
  unsigned launch_blocks() const { return 0; }
  unsigned launch_threads() const { return 0; }
};
template <class Kernel>
using DeviceFor = std::conditional_t<std::is_same_v<Kernel, CubicSpline<1>>,
                                     gpu::DeviceLayers<CubicSpline<1>>, NoDevice>;
#endif

template <class Kernel>
class EngineFor final : public ResidentLayer::Engine {
 public:
  using Model = gpu::LayerModel<Kernel, IkwParticleSystem>;

  EngineFor(ResidentLayer::Where where, ParticleStore& store, SphOperator& sph,
            ThreeStageClosure& closure, GasPhaseOperator& gas, const SphSettings& ss, bool strang,
            bool fma, bool own_device = true, const std::string& layout = "auto")
      : where_(where), store_(store), sph_(sph), gas_(gas) {
    const GasPhaseSettings& gs = gas.settings();
    method_ = gs.method;
    const SphLayerConstants k = sph.layer_constants();
    Model& m = model_;
    m.n = static_cast<long>(sph.particle_count());
    m.pair = {k.h, k.inv_h, k.grad_const, k.r2max, k.av};
    m.radius = k.radius;
    m.cfl = ss.cfl;
    m.outer_only = ss.surface_pressure == "outer";
    m.p_ambient = ss.p_ambient;
    m.pressure_reference = m.outer_only ? 0.0 : ss.p_ambient;
    m.face = 1.0;  // a particle's face, spacing^(D - 1): 1 in 1D
    m.law = closure.law();
    m.K_switch = gs.K_switch;
    m.ring_phase = gs.ring_phase > 0.0 && gs.ikw.K0 > 0.0 ? gs.ring_phase : 0.0;
    m.rate_window = gs.rate_window;
    m.k_cap = gs.k_cap;
    m.hyperbolic = gs.hyperbolic;
    m.continuity_rate = gs.continuity_rate;
    m.tol.rtol = gs.rtol;
    m.tol.atol[0] = gs.atol[0];
    m.tol.atol[1] = gs.atol[1];
    m.ctl = gs.control;
    m.strang = strang;
    m.verlet = ss.time_integrator == "verlet";
    bind_host_arrays();
#ifdef BUBBLY_HAVE_CUDA
    if (where_ == ResidentLayer::Where::device && own_device) {
      try {
        if constexpr (std::is_same_v<DeviceFor<Kernel>, NoDevice>)
          throw std::runtime_error("the device layer is built for the cubic spline only");
        else
          device_ = std::make_unique<DeviceFor<Kernel>>(std::vector<Model>{m}, 0, fma,
                                                        gpu::layer_layout_named(layout));
      } catch (const std::runtime_error& e) {
        throw std::runtime_error(std::string("backend = \"cuda\": ") + e.what());
      }
    }
#else
    (void)fma;
    (void)own_device;
    (void)layout;
    if (where_ == ResidentLayer::Where::device)
      throw std::runtime_error("backend = \"cuda\": this build has no CUDA backend");
#endif
  }

  void run_to(double target, double t_stop, long max_steps, const StepRule& rule,
              ResidentLayer::Clock& clock) override {
    if (!started_) {
      start(clock.t);
      first_timed_step_ = clock.steps;
    }
    scalars_.t = clock.t;
    scalars_.last_dt = clock.last_dt;
    scalars_.steps = clock.steps;
    do {
      scalars_.stopped_for_events = 0;
      if (where_ == ResidentLayer::Where::host) {
        run_on_host(target, t_stop, max_steps, rule);
      } else {
#ifdef BUBBLY_HAVE_CUDA
        if (launched_) {
          // The steps the last synchronise() launched behind its fields: these, from this
          // clock, or the device has gone where the scheduler does not expect.
          const NextRun& l = *launched_;
          if (l.target != target || l.t_stop != t_stop || l.max_steps != max_steps ||
              l.rule.first_step_fraction != rule.first_step_fraction ||
              l.rule.max_growth != rule.max_growth || l.rule.even_steps != rule.even_steps ||
              l.clock.t != clock.t || l.clock.last_dt != clock.last_dt ||
              l.clock.steps != clock.steps)
            throw std::logic_error("resident layer: run_to is not the one continue_to announced");
          launched_.reset();
          device_->finish_run();
        } else {
          device_->upload_scalars(0, scalars_);
          device_->run_to(method_, target, t_stop, max_steps, rule);
        }
        seconds += device_->last_run_seconds();
        ++launches;
        device_->download(0, host_, false, events_);
#endif
      }
      report();
    } while (scalars_.stopped_for_events);
    if (scalars_.steps != clock.steps) stale_ = true;
    clock = {scalars_.t, scalars_.last_dt, scalars_.steps};
    if (scalars_.failure != gpu::failure_none) fail();
  }

  void counters(Sums& out) const override {
    if (scalars_.time_phases && host_bubble_phases > 0) {
      // The emulation's diagnostic (BUBBLY_GPU_PHASE_TIMES=1, as the device's phase times):
      // what the device's phases would wait for in the bubbles.
      out.emplace_back("emulated_bubble_phases", static_cast<double>(host_bubble_phases));
      out.emplace_back("emulated_bubble_rhs_critical", static_cast<double>(host_critical_rhs));
      // The barriers the device would take (each phase's end), over the steps: 4 a step where
      // the cell order stood and there was no foam, more where it did not.
      out.emplace_back("emulated_barriers", static_cast<double>(host_barriers));
    }
    if (scalars_.time_phases && host_foam_phases > 0) {
      out.emplace_back("emulated_foam_phases", static_cast<double>(host_foam_phases));
      out.emplace_back("emulated_foam_evaluations_critical",
                       static_cast<double>(host_critical_foam));
    }
#ifdef BUBBLY_HAVE_CUDA
    if (!device_ || device_->launch_blocks() == 0) return;
    out.emplace_back("gpu_blocks", static_cast<double>(device_->launch_blocks()));
    out.emplace_back("gpu_threads_per_block", static_cast<double>(device_->launch_threads()));
    // The kernels' own time (from an event before each launch to one after it) and their
    // number: the run's wall time less this is the host's share (output, launches, start).
    out.emplace_back("gpu_kernel_seconds", seconds);
    out.emplace_back("gpu_launches", static_cast<double>(launches));
    // Per step of this process's launches (a restart's earlier steps are not counted); the
    // cycles are the scalars' as the last download brought them back.
    const long steps = scalars_.steps - first_timed_step_;
    if (!scalars_.time_phases || steps <= 0) return;
    for (int k = 0; k < gpu::layer_phase_slots; ++k)
      if (scalars_.phase_cycles[k] > 0)
        out.emplace_back(
            fmt::format("gpu_barrier_{:02}_cycles_per_step", k),
            static_cast<double>(scalars_.phase_cycles[k]) / static_cast<double>(steps));
    // The warps' own work in each phase (the cluster layout): its mean over the warps and
    // the slowest warp's, per step, and which warp that is.
    const int warps = device_->launch_blocks() * device_->launch_threads() / 32;
    const auto per_step = [&](double v) { return v / static_cast<double>(steps); };
    for (int k = 0; k < gpu::layer_phase_slots; ++k) {
      const unsigned long long* work = scalars_.warp_work[k];
      const int counted = std::min(warps, gpu::layer_max_timed_warps);
      const double sum = std::accumulate(work, work + counted, 0.0);
      if (sum == 0.0) continue;
      const auto* slowest = std::max_element(work, work + counted);
      out.emplace_back(fmt::format("gpu_barrier_{:02}_warp_mean_cycles_per_step", k),
                       per_step(sum / counted));
      out.emplace_back(fmt::format("gpu_barrier_{:02}_slowest_warp_cycles_per_step", k),
                       per_step(static_cast<double>(*slowest)));
      out.emplace_back(fmt::format("gpu_barrier_{:02}_slowest_warp", k),
                       static_cast<double>(slowest - work));
      // Each warp's own, for telling apart the warps that hold bubbles from those that hold
      // the foam's closures (the work order puts them on different warps).
      for (int w = 0; w < counted; ++w)
        out.emplace_back(fmt::format("gpu_barrier_{:02}_warp_{:02}_cycles_per_step", k, w),
                         per_step(static_cast<double>(work[w])));
    }
#else
    (void)out;
#endif
  }

  void break_cell_order(long k) override {
    if (where_ != ResidentLayer::Where::host || !started_)
      throw std::logic_error("break_cell_order: the host emulation, after its first run_to");
    if (k < 0 || k + 1 >= model_.n) throw std::out_of_range("break_cell_order: no such entry");
    std::swap(host_.by_cell[k], host_.by_cell[k + 1]);
    host_.slot[host_.by_cell[k]] = static_cast<int>(k);
    host_.slot[host_.by_cell[k + 1]] = static_cast<int>(k + 1);
  }

  void break_position_order() override {
    if (where_ != ResidentLayer::Where::host || !started_ || !scalars_.by_x_ready)
      throw std::logic_error("break_position_order: the host emulation, once it has an order by x");
    for (long k = 0; k + 1 < model_.n; ++k) {
      if (host_.stage[host_.by_x[k]] != stage_foam) continue;
      std::swap(host_.by_x[k], host_.by_x[k + 1]);
      host_.x_place[host_.by_x[k]] = static_cast<int>(k);
      host_.x_place[host_.by_x[k + 1]] = static_cast<int>(k + 1);
      return;
    }
    throw std::logic_error("break_position_order: no stage-2 particle");
  }

  // --- for an ensemble, whose device holds every member's arrays ---------------------------
  const Model& model() const { return model_; }
  gpu::LayerArrays& host_arrays() { return host_; }
  gpu::LayerScalars& scalars() { return scalars_; }
  std::vector<gpu::StageEvent>& pending_events() { return events_; }
  /// The modules' state into the host arrays, the clock at t0.
  void start_member(double t0) {
    start(t0);
    scalars_.t = t0;
  }
  /// After a run of the ensemble's device: stage changes, counters and accumulators handed
  /// to the modules; a failure is kept in the scalars, not thrown.
  void report_member() {
    report();
    stale_ = true;
  }
  /// After the ensemble's device synchronised the fields into the host arrays.
  void finish_member() {
    stale_ = false;
    gas_.interpolate_concentration();
  }
  void continue_to(double target, double t_stop, long max_steps, const StepRule& rule) override {
#ifdef BUBBLY_HAVE_CUDA
    if (where_ == ResidentLayer::Where::device && started_ && device_)
      next_ = NextRun{target, t_stop, max_steps, rule, {}};
#else
    (void)target;
    (void)t_stop;
    (void)max_steps;
    (void)rule;
#endif
  }
  void synchronise() override {
    if (!started_) {  // nothing has run here yet: the modules' own synchronise()
      next_.reset();
      gas_.synchronise();
      sph_.synchronise();
      gas_.after_synchronise();
      return;
    }
    if (where_ == ResidentLayer::Where::host) {
      gpu::HostExec ex;
      gpu::layer_synchronise(ex, model_, host_, stale_);
    } else {
#ifdef BUBBLY_HAVE_CUDA
      if (next_) {
        // The next interval's steps go to the device behind the fields' copy: the host then
        // waits for the copy alone, and writes the output while they run.
        device_->synchronise_then_launch(stale_, method_, next_->target, next_->t_stop,
                                         next_->max_steps, next_->rule);
        launched_ = next_;
        launched_->clock = {scalars_.t, scalars_.last_dt, scalars_.steps};
        next_.reset();
        device_->take_fields(host_);
      } else {
        device_->synchronise(stale_);
        device_->download(0, host_, true, events_);
      }
#endif
      report();
    }
    stale_ = false;
    gas_.interpolate_concentration();
    hand_back();
  }

 private:
  /// The rest of the layer's state to the operators, with what report() handed them: the
  /// last sweep's rates and the gas phase's step state. Their checkpoints are then the
  /// layer's, and a restart starts the layer from them (start()).
  void hand_back() {
    sph_.take_rates({scalars_.c_max, scalars_.mu_max, scalars_.impulse, scalars_.ambient_impulse,
                     scalars_.ambient_work, scalars_.have_rates != 0},
                    host_.acc, host_.drho, host_.neighbours);
    gas_.take_step_state(scalars_.t_last, scalars_.by_x_ready ? host_.by_x : nullptr, host_.entered,
                         host_.rate);
  }

  void bind_host_arrays() {
    const auto n = static_cast<std::size_t>(model_.n);
    gpu::LayerArrays& a = host_;
    a.x = store_.data("x");
    a.v = store_.data("v");
    a.m = store_.data("m");
    a.rho = store_.data("rho");
    a.p = store_.data("p");
    a.c = store_.data("c");
    a.R = store_.data("R");
    a.Rdot = store_.data("Rdot");
    a.h_bubble = store_.data("h_bubble");
    a.stage = store_.data("stage");
    a.K = store_.data("K");
    a.p_gas = store_.data("p_gas");
    a.K3 = store_.data("K3");
    a.t3 = store_.data("t3");
    a.Kdot = store_.data("Kdot");
    double** doubles[] = {&a.acc,         &a.drho,        &a.pr2,           &a.inv_rho2,
                          &a.x0,          &a.v0,          &a.rho0,          &a.rate,
                          &a.near_force,  &a.ambient_acc, &a.ambient_power, &a.bubble_t,
                          &a.K_start,     &a.p_start,     &a.c_start,       &a.p_gas_start,
                          &a.K_end,       &a.p_end,       &a.c_end,         &a.p_gas_end,
                          &a.Kdot_before, &a.x_mid,       &a.v_mid,         &a.rho_mid,
                          &a.R_half,      &a.Rdot_half,   &a.h_half};
    doubles_.resize(std::size(doubles));
    for (std::size_t k = 0; k < std::size(doubles); ++k) {
      doubles_[k].assign(n, 0.0);
      *doubles[k] = doubles_[k].data();
    }
    int** ints[] = {&a.neighbours,    &a.cell,  &a.by_cell, &a.slot,    &a.by_x,         &a.entered,
                    &a.bubble_status, &a.outer, &a.work,    &a.x_place, &a.foam_finished};
    ints_.resize(std::size(ints));
    for (std::size_t k = 0; k < std::size(ints); ++k) {
      const bool work = ints[k] == &a.work;
      ints_[k].assign(n + (work ? static_cast<std::size_t>(gpu::layer_work_padding) : 0), 0);
      *ints[k] = ints_[k].data();
    }
    host_events_.resize(static_cast<std::size_t>(std::max<long>(4096, 4 * model_.n)));
    a.events = host_events_.data();
    a.event_capacity = static_cast<long>(host_events_.size());
    a.s = &scalars_;
  }

  /// The modules' state as it is now: the SPH operator's rates and bound, the gas phase's
  /// filter starts; the cell list and the position order from the identity, as the CPU's.
  void start(double t0) {
    const auto n = static_cast<std::size_t>(model_.n);
    const SphRunState r = sph_.run_state();
    std::copy(sph_.acceleration(), sph_.acceleration() + n, host_.acc);
    std::copy(sph_.density_rate(), sph_.density_rate() + n, host_.drho);
    std::copy(sph_.neighbour_counts(), sph_.neighbour_counts() + n, host_.neighbours);
    const std::vector<char>& entered = gas_.entered_foam();
    for (std::size_t i = 0; i < n; ++i) {
      host_.by_cell[i] = host_.slot[i] = host_.by_x[i] = host_.x_place[i] = static_cast<int>(i);
      host_.entered[i] = i < entered.size() ? entered[i] : 0;
    }
    scalars_ = {};
    scalars_.t_last = t0;
    scalars_.c_max = r.c_max;
    scalars_.mu_max = r.mu_max;
    scalars_.impulse = r.wall_impulse;
    scalars_.ambient_impulse = r.ambient_impulse;
    scalars_.ambient_work = r.ambient_work;
    scalars_.have_rates = r.have_rates ? 1 : 0;
    scalars_.bubble_failed = static_cast<int>(model_.n);
    scalars_.n_work = gpu::layer_work_order(host_.stage, model_.n, host_.work);
    scalars_.stage_change_step = -1;
    // A diagnostic (gpu/README.md): the device's cycles per barrier of a step.
    const char* timing = std::getenv("BUBBLY_GPU_PHASE_TIMES");
    scalars_.time_phases = timing && std::string(timing) == "1" ? 1 : 0;
    // The position order the cell rates' sort starts from (ties keep it), once there is one.
    const std::vector<std::size_t>& order = gas_.position_order();
    if (!order.empty()) {
      for (std::size_t k = 0; k < n; ++k) {
        host_.by_x[k] = static_cast<int>(order[k]);
        host_.x_place[order[k]] = static_cast<int>(k);
      }
      scalars_.by_x_ready = 1;
    }
#ifdef BUBBLY_HAVE_CUDA
    if (device_) device_->upload(0, host_);
#endif
    started_ = true;
  }

  void run_on_host(double target, double t_stop, long max_steps, const StepRule& rule) {
    gpu::HostExec ex;
    switch (method_) {
      case ode::Method::dopri5:
        gpu::layer_run_to<ode::Dopri5>(ex, model_, host_, target, t_stop, max_steps, rule);
        break;
      case ode::Method::rosenbrock:
        gpu::layer_run_to<ode::Rosenbrock>(ex, model_, host_, target, t_stop, max_steps, rule);
        break;
      case ode::Method::rk4:
        gpu::layer_run_to<ode::Rk4>(ex, model_, host_, target, t_stop, max_steps, rule);
        break;
      case ode::Method::cvode:
        throw std::invalid_argument("the resident layer cannot run cvode");
    }
    host_barriers += ex.barriers;
    host_critical_rhs += ex.critical_rhs;
    host_bubble_phases += ex.bubble_phases;
    host_critical_foam += ex.critical_foam;
    host_foam_phases += ex.foam_phases;
    const auto recorded = static_cast<std::size_t>(scalars_.event_count);
    events_.insert(events_.end(), host_events_.begin(),
                   host_events_.begin() + static_cast<long>(recorded));
    scalars_.event_count = 0;
  }

  /// Hands the state that the modules report back: stage changes in the CPU's order (by step,
  /// then 1 -> 2 before 2 <-> 3, then by particle), the bubble counters since the last call,
  /// the accumulators.
  void report() {
    std::sort(events_.begin(), events_.end(),
              [](const gpu::StageEvent& a, const gpu::StageEvent& b) {
                if (a.step != b.step) return a.step < b.step;
                if (a.loop != b.loop) return a.loop < b.loop;
                return a.particle < b.particle;
              });
    for (const gpu::StageEvent& e : events_)
      gas_.record_stage_change(
          {e.t, e.particle, e.from, e.to, e.K_before, e.K_after, e.p_before, e.p_after});
    events_.clear();
    const unsigned long long* s = scalars_.stats;
    auto delta = [&](int k) { return static_cast<long>(s[k] - reported_[k]); };
    ode::Stats st;
    st.steps = delta(gpu::layer_steps);
    st.rejected = delta(gpu::layer_rejected);
    st.rhs_evals = delta(gpu::layer_rhs);
    st.jac_evals = delta(gpu::layer_jac);
    st.lu_decompositions = delta(gpu::layer_lu);
    st.newton_iterations = delta(gpu::layer_newton);
    gas_.add_stats(st);
    std::copy(s, s + gpu::layer_stat_count, reported_);
    sph_.set_run_state({scalars_.c_max, scalars_.mu_max, scalars_.impulse, scalars_.ambient_impulse,
                        scalars_.ambient_work, true});
  }

 public:
  /// What the CPU operators' RunFailure would say.
  Failure failure_record() const {
    const long i = scalars_.failure_particle;
    switch (scalars_.failure) {
      case gpu::failure_density:
        return {i, scalars_.failure_t, "rho", fmt::format("density {}", scalars_.failure_value)};
      case gpu::failure_velocity:
        return {i, scalars_.failure_t, "v", "non-finite velocity or position"};
      default:
        return {i, scalars_.failure_t, "R",
                std::string("bubble integrator: ") +
                    ode::status_text(static_cast<ode::Status>(scalars_.failure_status))};
    }
  }

 private:
  /// The RunFailure the CPU operators would have thrown, with the fields as they are.
  [[noreturn]] void fail() {
#ifdef BUBBLY_HAVE_CUDA
    if (device_) device_->download(0, host_, true, events_);
#endif
    throw RunFailure(failure_record());
  }

  ResidentLayer::Where where_;
  ParticleStore& store_;
  SphOperator& sph_;
  GasPhaseOperator& gas_;
  ode::Method method_;
  Model model_{};
  gpu::LayerArrays host_{};
  gpu::LayerScalars scalars_{};
  std::vector<std::vector<double>> doubles_;
  std::vector<std::vector<int>> ints_;
  std::vector<gpu::StageEvent> host_events_, events_;
  unsigned long long reported_[gpu::layer_stat_count] = {};
  bool started_ = false;
  bool stale_ = false;         ///< steps taken since the last synchronise()
  long first_timed_step_ = 0;  ///< the clock's steps at the first run_to (phase timing)
  /// A run_to's arguments and the clock it starts from.
  struct NextRun {
    double target, t_stop;
    long max_steps;
    StepRule rule;
    ResidentLayer::Clock clock;
  };
  std::optional<NextRun> next_;      ///< continue_to's, for the next synchronise()
  std::optional<NextRun> launched_;  ///< on the device since the last synchronise()
#ifdef BUBBLY_HAVE_CUDA
  std::unique_ptr<DeviceFor<Kernel>> device_;
#endif
};

}  // namespace

ResidentLayer::ResidentLayer(Where where, ParticleStore& store, SphOperator& sph,
                             ThreeStageClosure& closure, GasPhaseOperator& gas,
                             const SphSettings& s, bool strang, bool fused_multiply_add,
                             bool own_device, const std::string& cuda_layout) {
  if (s.kernel == "wendland_c2")
    engine_ = std::make_unique<EngineFor<WendlandC2<1>>>(
        where, store, sph, closure, gas, s, strang, fused_multiply_add, own_device, cuda_layout);
  else
    engine_ = std::make_unique<EngineFor<CubicSpline<1>>>(
        where, store, sph, closure, gas, s, strang, fused_multiply_add, own_device, cuda_layout);
}

ResidentLayer::~ResidentLayer() = default;

void ResidentLayer::run_to(double target, double t_stop, long max_steps, const StepRule& rule,
                           Clock& clock) {
  engine_->run_to(target, t_stop, max_steps, rule, clock);
}

void ResidentLayer::synchronise() { engine_->synchronise(); }

void ResidentLayer::continue_to(double target, double t_stop, long max_steps,
                                const StepRule& rule) {
  engine_->continue_to(target, t_stop, max_steps, rule);
}

double ResidentLayer::run_seconds() const { return engine_->seconds; }

unsigned long long ResidentLayer::emulated_barriers() const { return engine_->host_barriers; }
ResidentLayer::CriticalPath ResidentLayer::emulated_critical_path() const {
  return {engine_->host_critical_rhs, engine_->host_bubble_phases, engine_->host_critical_foam,
          engine_->host_foam_phases};
}

void ResidentLayer::counters(Sums& out) const { engine_->counters(out); }
void ResidentLayer::emulate_broken_cell_order(long k) { engine_->break_cell_order(k); }
void ResidentLayer::emulate_broken_position_order() { engine_->break_position_order(); }

// --- LayerEnsemble ------------------------------------------------------------------------

namespace {
using CubicEngine = EngineFor<CubicSpline<1>>;
}

/// The members' engines and the device holding every member's arrays; the stepper the
/// scheduler drives: every member to the next output time in one launch.
struct LayerEnsemble::Device final : public Stepper {
  std::vector<CubicEngine*> engines;
  std::vector<std::optional<Failure>>* failures = nullptr;
  ode::Method method = ode::Method::dopri5;
  double seconds = 0.0;
#ifdef BUBBLY_HAVE_CUDA
  std::unique_ptr<gpu::DeviceLayers<CubicSpline<1>>> layers;
#endif

  void run_to(double target, double t_stop, long max_steps, const StepRule& rule,
              Clock& clock) override {
#ifdef BUBBLY_HAVE_CUDA
    bool again = true;
    while (again) {
      again = false;
      layers->run_to(method, target, t_stop, max_steps, rule);
      seconds += layers->last_run_seconds();
      for (std::size_t k = 0; k < engines.size(); ++k) {
        CubicEngine& e = *engines[k];
        layers->download(static_cast<int>(k), e.host_arrays(), false, e.pending_events());
        e.report_member();
        if (e.scalars().stopped_for_events) {
          e.scalars().stopped_for_events = 0;
          layers->upload_scalars(static_cast<int>(k), e.scalars());
          again = true;
        }
      }
    }
#else
    (void)target, (void)max_steps, (void)rule;
#endif
    // The ensemble's clock: the members still running are all at the target (or stopped by
    // max_steps); a failed member stays where it failed.
    double t = t_stop;
    long steps = 0;
    for (std::size_t k = 0; k < engines.size(); ++k) {
      const gpu::LayerScalars& sc = engines[k]->scalars();
      if (sc.failure != gpu::failure_none) {
        if (!(*failures)[k]) (*failures)[k] = engines[k]->failure_record();
        continue;
      }
      t = std::min(t, sc.t);
      steps = std::max(steps, sc.steps);
      clock.last_dt = sc.last_dt;
    }
    clock.t = t;
    clock.steps = steps;
  }

  void synchronise() override {
#ifdef BUBBLY_HAVE_CUDA
    layers->synchronise(true);
    for (std::size_t k = 0; k < engines.size(); ++k) {
      CubicEngine& e = *engines[k];
      layers->download(static_cast<int>(k), e.host_arrays(), true, e.pending_events());
      e.report_member();
      e.finish_member();
    }
#endif
  }
};

LayerEnsemble::LayerEnsemble(const std::vector<Scene>& scenes, ResidentLayer::Where where,
                             bool fused_multiply_add)
    : where_(where), failures_(scenes.size()) {
  if (scenes.empty()) throw std::invalid_argument("an ensemble needs at least one scene");
  const Scene& first = scenes.front();
  for (const Scene& scene : scenes) {
    for (const char* key : {"integrator.integrator", "sph.kernel", "eos.closure"})
      if (scene.string(key) != first.string(key))
        scene.fail(key, fmt::format("the members of an ensemble share {} (\"{}\" in {})", key,
                                    first.string(key), first.file()));
    if (scene.real("t_end") != first.real("t_end") ||
        scene.reals("times") != first.reals("times") ||
        series_interval(scene) != series_interval(first))
      scene.fail("t_end", "the members of an ensemble share t_end, times and dt_out");
    const std::string layout = scene.string("cuda_layout");
    if (layout != "auto" && layout != "block")
      scene.fail("cuda_layout",
                 fmt::format("cuda_layout = \"{}\" is for a single scene; an ensemble runs "
                             "one block per member (use \"auto\" or \"block\")",
                             layout));
    members_.push_back(std::make_unique<ParticleSimulation>(scene, false));
    ParticleSimulation& m = *members_.back();
    if (where == ResidentLayer::Where::host) {
      m.emulate_resident_layer();
    } else {
      check_resident_layer_scene(scene);
      if (scene.string("eos.closure") != "three_stage")
        scene.fail("eos.closure", "the resident layer carries the three-stage scheme only");
    }
  }
  if (where == ResidentLayer::Where::host) return;
#ifdef BUBBLY_HAVE_CUDA
  device_ = std::make_unique<Device>();
  device_->failures = &failures_;
  std::vector<CubicEngine::Model> models;
  for (auto& m : members_) {
    m->attach_resident(ResidentLayer::Where::device, fused_multiply_add, false);
    auto* e = static_cast<CubicEngine*>(m->resident_layer()->engine_.get());
    device_->engines.push_back(e);
    models.push_back(e->model());
  }
  device_->method = GasPhaseSettings::from_scene(first).method;
  try {
    device_->layers =
        std::make_unique<gpu::DeviceLayers<CubicSpline<1>>>(models, 0, fused_multiply_add);
  } catch (const std::runtime_error& e) {
    throw std::runtime_error(std::string("ensemble: ") + e.what());
  }
#else
  (void)fused_multiply_add;
  throw std::runtime_error("ensemble: this build has no CUDA backend");
#endif
}

LayerEnsemble::~LayerEnsemble() = default;

double LayerEnsemble::time(std::size_t k) const {
  if (device_) return device_->engines.at(k)->scalars().t;
  return members_.at(k)->scheduler().time();
}

long LayerEnsemble::steps(std::size_t k) const {
  if (device_) return device_->engines.at(k)->scalars().steps;
  return members_.at(k)->scheduler().steps();
}

namespace {
/// Tells each member's observer what the ensemble's scheduler tells it, after the fields are
/// back on the host; a failed member's output stops where it failed.
struct MemberObservers final : Observer {
  const std::vector<Observer*>& observers;
  const std::vector<std::optional<Failure>>& failures;
  MemberObservers(const std::vector<Observer*>& o, const std::vector<std::optional<Failure>>& f)
      : observers(o), failures(f) {}
  void series(double t) override {
    for (std::size_t k = 0; k < observers.size(); ++k)
      if (observers[k] && !failures[k]) observers[k]->series(t);
  }
  void snapshot(double t) override {
    for (std::size_t k = 0; k < observers.size(); ++k)
      if (observers[k] && !failures[k]) observers[k]->snapshot(t);
  }
};
}  // namespace

void LayerEnsemble::run(long max_steps, const std::vector<Observer*>& observers) {
  if (where_ == ResidentLayer::Where::host) {
    for (std::size_t k = 0; k < members_.size(); ++k) {
      try {
        members_[k]->run_quiet(max_steps, k < observers.size() ? observers[k] : nullptr);
      } catch (const RunFailure& f) {
        failures_[k] = f.failure();
      }
      seconds_ += members_[k]->resident_layer()->run_seconds();
    }
    return;
  }
#ifdef BUBBLY_HAVE_CUDA
  for (std::size_t k = 0; k < device_->engines.size(); ++k) {
    device_->engines[k]->start_member(0.0);
    device_->layers->upload(static_cast<int>(k), device_->engines[k]->host_arrays());
  }
  SchedulerSettings s = scheduler_settings(members_.front()->scene());
  s.max_steps = max_steps;
  Scheduler scheduler(s, {});
  scheduler.set_stepper(device_.get());
  MemberObservers forward(observers, failures_);
  scheduler.run(0.0, observers.empty() ? nullptr : &forward);
  seconds_ = device_->seconds;
#else
  (void)max_steps;
#endif
}

}  // namespace bubbly
