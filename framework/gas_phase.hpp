#pragma once
// The gas phase of a bubbly layer: the seed's three-stage scheme for the concentration K
// (model.md §3) and the single-closure model (1) it is compared with.
//
//   ThreeStageClosure  (Closure)   p, c, K, p_gas from rho and the particle's stage:
//                                  stage 1 from (rho, R): the IKW closure, R held;
//                                  stage 2: model (1), K = 1 - rho/rho0, p = p_void;
//                                  stage 3: K from the stage-3 law, p = p_void.
//   GasPhaseOperator   (Operator)  the bubble step: every stage-1 particle's rho-frozen
//                                  (R, R') system integrated over the step by the scene's
//                                  integrator; stage-3 K advanced by its law; after each
//                                  step the stage changes (stages.csv) and K_interp for output.
//   TwoPhaseClosure    (Closure)   model (1) alone from t = 0 (no bubbles).
//
// The decisions the seed leaves open, and why, are in docs/gas-concentration.md.
#include <memory>
#include <string>
#include <vector>

#include "framework/module.hpp"
#include "framework/scene.hpp"
#include "framework/sph_hydro.hpp"
#include "physics/gas_laws.hpp"
#include "physics/ikw_particle.hpp"
#include "physics/three_stage.hpp"
#include "solvers/batch_types.hpp"
#include "solvers/method.hpp"
#include "solvers/ode.hpp"

namespace bubbly {

namespace gpu {
class GpuBubbleBatch;  // gpu/ode_batch.hpp, in builds with CUDA
}

struct GasPhaseSettings {
  IkwParams ikw;  ///< the medium's initial state: liquid, p1, K0, R0, gamma, wall terms
  std::vector<std::string> laws;  ///< bubble.laws: the gas-phase laws (physics/gas_laws.hpp)
  GasLawParameters law_parameters{};
  double p_ambient = 101325.0;
  double K_switch = 0.2;         ///< stage 1 -> 2
  double Rdot0 = 0.0;            ///< initial bubble wall velocity, m/s
  bool frozen_pressure = false;  ///< the bubble step holds p instead of rho (counter-example)
  VoidPressure p_void = VoidPressure::gas;
  bool hyperbolic = false;       ///< the stage-3 law: linear (the seed) or hyperbolic
  bool continuity_rate = false;  ///< the rate of K is model (1)'s continuity rate, not the cell's
  double rate_window = 1e-6;     ///< time constant of the K-rate filter of stage 2, s
  bool wall = true;              ///< a mirror wall at x = 0 (the nearest particle of the first)
  double k_cap = 1.0 - 1e-9;     ///< where the linear law is held
  double ring_phase = 1.0;       ///< step bound: fastest bubble rate x step (0: none)
  ode::Method method = ode::Method::dopri5;
  double rtol = 1e-8;
  std::vector<double> atol{1e-13, 1e-5};  ///< one per component of the bubble system
  ode::StepControl control{};
  int threads = 1;
  bool cuda = false;  ///< backend = "cuda": the whole coupled step on the GPU (resident layer)

  /// `layer` is the table of the layer's keys (p_initial, p_ambient): "sph" or "grid".
  static GasPhaseSettings from_scene(const Scene& scene, const std::string& layer = "sph");

  /// The bubble system of the laws at mixture density rho (throws std::invalid_argument for a
  /// composition the registration list lacks).
  BubbleMedium system(double rho) const;
  /// The particle fields of the laws' states, in the system's order (none without laws).
  std::vector<StateInfo> law_states() const;
};

/// The fields of the laws' states, for a module that reads or writes them.
std::vector<FieldUse> law_state_fields(const GasPhaseSettings& s, Access access);
/// Their data in the store, in the system's order.
std::vector<double*> law_state_data(const GasPhaseSettings& s, ParticleStore& store);
/// Every element's bubble at t = 0: R0, R'0 and the laws' initial states.
void initial_bubble_states(const BubbleMedium& system, const GasPhaseSettings& s, std::size_t n,
                           double* R, double* Rdot, const std::vector<double*>& states);

class ThreeStageClosure final : public Closure {
 public:
  explicit ThreeStageClosure(const GasPhaseSettings& s);
  std::string name() const override { return "eos.three_stage"; }
  std::vector<FieldUse> fields() const override;
  void bind(ParticleStore& store) override;
  void evaluate(std::size_t n) override;
  void evaluate_one(std::size_t i);
  double equilibrium_density(double p) const override;
  double specific_energy(std::size_t i, double p_out) const override;
  /// Gas and bubble-kinetic energy per unit area (sums for probes.csv).
  void sums(Sums& out) const override;
  /// p_void of a particle whose gas is `content` times its initial amount.
  double void_pressure(double K, double rho, double content = 1.0) const {
    return law_.void_pressure(K, rho, content);
  }
  /// The IKW particle of the system at the initial density (with the laws' medium).
  const IkwParticleSystem& medium() const { return law_.medium; }
  /// The whole bubble system, laws included, at the initial density.
  const BubbleMedium& system() const { return system_; }
  /// The per-particle law (physics/three_stage.hpp), as the GPU backend evaluates it too.
  const ThreeStageLaw<IkwParticleSystem>& law() const { return law_; }

 private:
  /// Gas pressure and gas content (amount over initial) of element i's bubble.
  double gas_pressure(std::size_t i) const;
  double gas_content(std::size_t i) const;
  GasPhaseSettings s_;
  BubbleMedium system_;  ///< the rho-frozen system at the initial density
  /// Its IKW particle, the void gas and the void pressure.
  ThreeStageLaw<IkwParticleSystem> law_;
  double bubbles_per_mass_;
  std::size_t n_ = 0;
  const double *rho_ = nullptr, *R_ = nullptr, *Rdot_ = nullptr, *stage_ = nullptr, *m_ = nullptr;
  double *p_ = nullptr, *c_ = nullptr, *K_ = nullptr, *p_gas_ = nullptr;
  std::vector<double*> states_;  ///< the laws' states
};

/// The stage-1 bubble step of a layer, whatever carries the bubbles (SPH particles, grid
/// cells): each stage-1 element's closed (R, R') system, with its mixture density frozen (or,
/// with bubble.coupling = "frozen_pressure", its pressure), integrated over [t, t + dt] by the
/// scene's integrator in one batch, each element with its own step size carried between calls.
/// A failed bubble ends the run: RunFailure names the element.
class BubbleBatch {
 public:
  struct Fields {
    const double *rho, *p, *K, *stage;
    double *R, *Rdot, *h;
    std::vector<double*> states;  ///< the laws' states, in the system's order
  };
  BubbleBatch();
  ~BubbleBatch();
  BubbleBatch(BubbleBatch&&) noexcept;
  /// Integrates on the GPU from now on (backend = "cuda"); throws without a device or CUDA.
  void use_device();
  /// The largest step with every stage-1 element's linearised rate (physics/ikw_particle.hpp's
  /// Jacobian at its state now) times the step within s.ring_phase; infinity when unbounded.
  static double stable_step(const GasPhaseSettings& s, const IkwParticleSystem& medium,
                            std::size_t n, const Fields& f);
  /// Statistics of this call.
  ode::Stats advance(const GasPhaseSettings& s, const BubbleMedium& medium, std::size_t n,
                     const Fields& f, double t, double dt);

 private:
  ode::BatchResult integrate(const GasPhaseSettings& s, const BubbleMedium& medium, const Fields& f,
                             long m, double t0, double t1, const ode::BatchArrays& arrays);
  // The stage-1 elements and their states, kept between steps (no allocation per step).
  std::vector<std::size_t> batch_;
  std::vector<double> y_, hb_;
  std::vector<ode::Status> status_;
#ifdef BUBBLY_HAVE_CUDA
  std::vector<double> rho_batch_;             ///< the batch's frozen densities, packed
  std::unique_ptr<gpu::GpuBubbleBatch> gpu_;  ///< device buffers, kept between steps
#endif
};

class GasPhaseOperator final : public Operator {
 public:
  /// With s.cuda the steps are the resident layer's (framework/resident_layer.hpp), which takes
  /// the GPU; this operator then only reports them.
  GasPhaseOperator(const GasPhaseSettings& s, ThreeStageClosure& closure, SphOperator& sph);
  ~GasPhaseOperator() override;
  std::string name() const override { return "gas.three_stage"; }
  std::vector<FieldUse> fields() const override;
  void bind(ParticleStore& store) override;
  void initialise(double t0) override;
  void advance(double t, double dt) override;
  double stable_step() const override;
  void finish_step(double t) override;
  void synchronise() override;
  /// K_interp, after the hydrodynamics' synchronise() has closed the foam again (and, with
  /// summation density, summed rho): the interpolant of the K and rho that are written.
  void after_synchronise() override { interpolate_concentration(); }
  const EventTable* events() const override { return &stages_; }
  void counters(Sums& out) const override;
  void save(CheckpointWriter& out) const override;
  void restore(const CheckpointReader& in) override;
  /// ODE statistics summed over the run.
  const ode::Stats& ode_stats() const { return stats_; }

  /// One row of stages.csv.
  struct StageChange {
    double t;
    long particle;
    double from, to, K_before, K_after, p_before, p_after;
  };
  /// For a backend that takes the steps itself (the GPU): its stage changes and bubble
  /// statistics, reported as this operator's.
  void record_stage_change(const StageChange& change);
  void add_stats(const ode::Stats& s) { stats_ += s; }
  /// K_interp from the fields as they are.
  void interpolate_concentration() { sph_.interpolate(K_, K_interp_); }
  const GasPhaseSettings& settings() const { return s_; }
  /// Whether a particle entered stage 2 in the last step (its rate filter starts afresh).
  const std::vector<char>& entered_foam() const { return entered_foam_; }
  /// The particles by position as the last step left them (empty before the first stage-2
  /// particle: the cell rates have not been needed yet).
  const std::vector<std::size_t>& position_order() const { return order_; }
  /// Takes over what the other backend's last step left (at time t): the position order
  /// (null: not needed yet), who entered stage 2, the unfiltered rates of K. With the fields
  /// and the counters it already handed over, this operator's checkpoint is then the run's.
  void take_step_state(double t, const int* order, const int* entered, const double* rate);

 private:
  void switch_stage(std::size_t i, double to, double t);
  /// The rate of K of every stage-2 particle's cell (physics/three_stage.hpp) from its
  /// nearest particles, into rate_.
  void cell_rates();
  GasPhaseSettings s_;
  ThreeStageClosure& closure_;
  SphOperator& sph_;
  std::size_t n_ = 0;
  double *R_ = nullptr, *Rdot_ = nullptr, *stage_ = nullptr, *K_ = nullptr, *K_interp_ = nullptr,
         *K3_ = nullptr, *t3_ = nullptr, *Kdot_ = nullptr, *h_ = nullptr, *p_ = nullptr;
  std::vector<double*> states_;  ///< the laws' states
  const double *rho_ = nullptr, *x_ = nullptr, *v_ = nullptr;
  double t_last_ = 0.0;
  std::vector<std::size_t> order_;  ///< particles by position, kept sorted between steps
  std::vector<double> rate_;        ///< the unfiltered rate of K of stage-2 particles
  std::vector<char> entered_foam_;  ///< entered stage 2 this step: the filter starts
  BubbleBatch bubbles_;
  ode::Stats stats_{};
  EventTable stages_{"stages.csv", "t,particle,from,to,K_before,K_after,p_before,p_after", {}};
};

/// Model (1) from t = 0: K = 1 - rho/rho0 and p = p_void where rho < rho0, Tait elsewhere.
class TwoPhaseClosure final : public Closure {
 public:
  TwoPhaseClosure(const Tait& tait, double p_void) : tait_(tait), p_void_(p_void) {}
  std::string name() const override { return "eos.two_phase"; }
  std::vector<FieldUse> fields() const override;
  void bind(ParticleStore& store) override;
  void evaluate(std::size_t n) override;
  double equilibrium_density(double p) const override { return tait_density(tait_, p); }
  double specific_energy(std::size_t i, double p_out) const override;

 private:
  Tait tait_;
  double p_void_;
  const double* rho_ = nullptr;
  double *p_ = nullptr, *c_ = nullptr, *K_ = nullptr;
};

/// K_interp for output where a scene has K but no gas-phase operator (model (1) alone).
class ConcentrationInterpolant final : public Operator {
 public:
  explicit ConcentrationInterpolant(SphOperator& sph) : sph_(sph) {}
  std::string name() const override { return "gas.interpolant"; }
  std::vector<FieldUse> fields() const override;
  void bind(ParticleStore& store) override;
  void advance(double, double) override {}
  void after_synchronise() override;

 private:
  SphOperator& sph_;
  const double* K_ = nullptr;
  double* K_interp_ = nullptr;
};

/// The pressure of voids a scene names ([eos] p_void), in Pa, for closures without gas.
double void_pressure_from_scene(const Scene& scene);

}  // namespace bubbly
