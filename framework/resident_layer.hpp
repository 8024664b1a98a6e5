#pragma once
// The whole coupled step of an SPH layer with the three-stage scheme taken by one object, the
// phases of gpu/layer_phases.hpp, in place of the operators: on the GPU (backend = "cuda":
// the particle data stays on the device; the host is involved only at output times), or run
// on the host by the same phases (the emulation of the kernel that the tests compare with the
// CPU operators). It takes the scheduler's steps (Stepper) and hands the state back to the
// modules for output: the fields to the store, the accumulators to the SPH operator, the
// stage changes and bubble counters to the gas-phase operator.
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "framework/errors.hpp"
#include "framework/gas_phase.hpp"
#include "framework/scene.hpp"
#include "framework/scheduler.hpp"
#include "framework/sph_hydro.hpp"

namespace bubbly {

/// SceneError (naming the key and its value) unless the resident layer supports every choice
/// of an SPH scene with the three-stage closure: 1D, continuity density, a wall at x = 0,
/// frozen-density coupling, an integrator that runs on the device.
void check_resident_layer_scene(const Scene& scene);

class ResidentLayer final : public Stepper {
 public:
  enum class Where { device, host };
  /// Takes the modules' state as it is now at the first run_to. `fused_multiply_add` false:
  /// the device kernels built with -fmad=false (tests; ignored on the host). Throws
  /// std::runtime_error without a device (Where::device).
  /// `own_device` false: a member of a LayerEnsemble, whose device holds its arrays.
  /// `cuda_layout`: the scene's key of that name (gpu::LayerLayout).
  ResidentLayer(Where where, ParticleStore& store, SphOperator& sph, ThreeStageClosure& closure,
                GasPhaseOperator& gas, const SphSettings& sph_settings, bool strang,
                bool fused_multiply_add = true, bool own_device = true,
                const std::string& cuda_layout = "auto");
  ~ResidentLayer() override;
  void run_to(double target, double t_stop, long max_steps, const StepRule& rule,
              Clock& clock) override;
  void synchronise() override;
  /// On the device, the next output interval's steps are launched right behind the fields'
  /// copy for this output, so that the host writes the output while they run (the host
  /// emulation and an ensemble member ignore it).
  void continue_to(double target, double t_stop, long max_steps, const StepRule& rule) override;
  /// Device (or host) seconds spent in run_to so far.
  double run_seconds() const;
  /// The barriers the phases have taken on the host (Where::host, the emulation): one per
  /// synchronisation the device executors would take (tests pin a step's count).
  unsigned long long emulated_barriers() const;
  /// The bubbles' critical path in the emulation (gpu::HostExec::critical_rhs): over the
  /// phases that stepped bubbles, the most right-hand sides one particle took in each, summed.
  /// Also in the counters as "emulated_bubble_rhs_critical" and "emulated_bubble_phases"
  /// with BUBBLY_GPU_PHASE_TIMES=1. The same for the foam's closure, an iteration
  /// (gpu::HostExec::critical_foam): "emulated_foam_evaluations_critical" and
  /// "emulated_foam_phases".
  struct CriticalPath {
    unsigned long long rhs = 0;               ///< summed over the phases
    unsigned long long phases = 0;            ///< phases that stepped bubbles
    unsigned long long foam_evaluations = 0;  ///< summed over the phases
    unsigned long long foam_phases = 0;       ///< phases that closed a foam particle
  };
  CriticalPath emulated_critical_path() const;
  /// Tests: swaps entries k and k + 1 of the emulation's order by (cell, index), as if two
  /// particles had changed places, so that the next step's sweep finds the order broken, sorts
  /// it and sweeps again (gpu::layer_predict). The host emulation only, after its first run_to
  /// (std::logic_error otherwise).
  void emulate_broken_cell_order(long k);
  /// Tests: swaps the first stage-2 particle of the emulation's order by x with the next one,
  /// as if they had changed places, so that the next step's closure pass finds the order
  /// broken after finishing the foam in it, sorts it and takes the foam's rates again
  /// (gpu::layer_finish_gas). The host emulation only, once it has an order by x and a stage-2
  /// particle (std::logic_error otherwise).
  void emulate_broken_position_order();
  /// The device's blocks and threads per block of the last launch ("gpu_blocks",
  /// "gpu_threads_per_block"; nothing on the host or in an ensemble).
  void counters(Sums& out) const;

  struct Engine;  // per kernel type (framework/resident_layer.cpp)

 private:
  friend class LayerEnsemble;
  std::unique_ptr<Engine> engine_;
};

class ParticleSimulation;

/// Many independent SPH scenes with the three-stage scheme stepped at once on one GPU, one
/// thread block per scene (the points of a study, copies with varied p_initial, K0, R0...):
/// each member is a ParticleSimulation whose modules get the state back at the end, as after
/// its own run. The members must share the integrator, the cubic spline, t_end and the output
/// times (each takes its own steps; they meet at the output times). With Where::host each
/// member is run alone by the emulated phases (the same answers, for tests without a device).
class LayerEnsemble {
 public:
  explicit LayerEnsemble(const std::vector<Scene>& scenes,
                         ResidentLayer::Where where = ResidentLayer::Where::device,
                         bool fused_multiply_add = true);
  ~LayerEnsemble();
  std::size_t size() const { return members_.size(); }
  ParticleSimulation& member(std::size_t k) { return *members_.at(k); }
  /// Runs every member from t = 0 to t_end (or max_steps), then synchronises the fields. A
  /// member that fails stops there (failure(k) says why); the others go on. observers[k], if
  /// given, is told member k's output times (a RunOutput writes its files).
  void run(long max_steps = -1, const std::vector<Observer*>& observers = {});
  /// Member k's clock: the time it reached and its steps.
  double time(std::size_t k) const;
  long steps(std::size_t k) const;
  bool failed(std::size_t k) const { return failures_.at(k).has_value(); }
  /// What stopped member k (failed(k) only).
  const Failure& failure(std::size_t k) const { return *failures_.at(k); }
  /// Device seconds of the kernels so far.
  double run_seconds() const { return seconds_; }

  struct Device;  // framework/resident_layer.cpp

 private:
  ResidentLayer::Where where_;
  std::vector<std::unique_ptr<ParticleSimulation>> members_;
  std::vector<std::optional<Failure>> failures_;
  std::unique_ptr<Device> device_;
  double seconds_ = 0.0;
};

}  // namespace bubbly
