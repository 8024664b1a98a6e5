#pragma once
// What a checkpoint of a run holds and when one is written: the `[checkpoint]` keys, the
// policy that decides when one is due, and the records of the parts every scene kind shares
// (the scene itself, the store's fields, each module's own state, the scheduler's state).
// The output folder's own records (how much of probes.csv and the event files belongs to the
// checkpointed state, the snapshots so far) are RunOutput's (framework/output.cpp).
#include <chrono>
#include <string>
#include <vector>

#include "framework/checkpoint.hpp"
#include "framework/fields.hpp"
#include "framework/module.hpp"
#include "framework/scene.hpp"
#include "framework/scheduler.hpp"

namespace bubbly {

/// The `[checkpoint]` tables: the intervals (every scene), at snapshot times (layer scenes).
std::vector<ModuleKeys> checkpoint_module_keys();

/// The checkpoint of the run whose output folder is `dir`: DIR/checkpoint/state.ckpt.
std::string checkpoint_path(const std::string& dir);

/// Reads the checkpoint of the run in `dir`; a missing one is a CheckpointError that says so.
CheckpointReader read_run_checkpoint(const std::string& dir);

/// When checkpoints are written.
class CheckpointPolicy {
 public:
  CheckpointPolicy() = default;
  /// From the scene's keys. Where a stepper takes the steps (the resident layer of backend =
  /// "cuda"), they are looked at only at the output times, where it returns.
  static CheckpointPolicy from_scene(const Scene& scene);
  bool enabled() const { return interval_ > 0 || wall_interval_ > 0 || at_snapshots_; }
  /// Whether one is due at simulated time t (a snapshot written in this step or not).
  bool due(double t, bool snapshot_written) const;
  /// The run continues from a checkpoint at t.
  void resumed_at(double t);
  /// A checkpoint at t was written. The tests' hook: with the environment variable
  /// BUBBLY_TEST_KILL_AFTER_CHECKPOINTS=N the process kills itself (SIGKILL) right after its
  /// N-th, a crash at a point a test can name.
  void written(double t);

 private:
  double interval_ = 0.0, wall_interval_ = 0.0;
  bool at_snapshots_ = false;
  long kill_after_ = 0, written_ = 0;
  double last_t_ = 0.0;
  std::chrono::steady_clock::time_point last_wall_ = std::chrono::steady_clock::now();
};

/// Refuses (CheckpointError) a checkpoint written for a scene other than `scene` (its resolved
/// text, defaults and --set applied, differs), naming the first line that differs.
void check_checkpoint_scene(const CheckpointReader& in, const Scene& scene);

/// The scene, the store's fields, every module's own state and the scheduler's state.
void save_run_state(CheckpointWriter& out, const Scene& scene, const ParticleStore& store,
                    const std::vector<const Module*>& modules, const SchedulerState& state);
/// Reads back what save_run_state wrote into a run built from the same scene, checking it
/// (the scene, field names and sizes, the modules, the scheduler's state against its
/// settings); returns the scheduler's state to resume from.
SchedulerState restore_run_state(const CheckpointReader& in, const Scene& scene,
                                 ParticleStore& store, const std::vector<Module*>& modules,
                                 const SchedulerSettings& settings);

}  // namespace bubbly
