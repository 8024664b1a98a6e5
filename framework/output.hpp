#pragma once
// A run's output folder (design.md): snapshots (one HDF5 file per output time, written under a
// temporary name and renamed, linked from snapshots.h5 by external links, so a crash leaves
// every finished snapshot readable), snapshots.xdmf, probes.csv, summary.json and the resolved
// scene.toml.
#include <cstdio>
#include <functional>
#include <memory>
#include <string>
#include <utility>
#include <vector>

#include "framework/checkpoint.hpp"
#include "framework/errors.hpp"
#include "framework/fields.hpp"
#include "framework/module.hpp"
#include "framework/progress.hpp"
#include "framework/restart.hpp"
#include "framework/scene.hpp"
#include "framework/scheduler.hpp"

namespace bubbly {

struct RunSummary {
  std::string status = "ok";
  Failure failure;  ///< when status is "failed"
  long steps = 0;
  double t_reached = 0.0;
  double wall_seconds = 0.0;
};

class RunOutput;
/// Runs `scheduler` from t = 0 into `output`, or from `resume` (a restored checkpoint's
/// state): a failed particle (RunFailure) ends the run as the summary's failure, not as an
/// exception; summary.json is written either way.
RunSummary run_to_output(Scheduler& scheduler, RunOutput& output,
                         const SchedulerState* resume = nullptr);

class RunOutput final : public Observer {
 public:
  /// A new run's folder (earlier results in it removed), or with `resume` the folder of the
  /// run that wrote that checkpoint, cut back to what the checkpoint's state had written
  /// (probes.csv and the event files truncated to their length then, later snapshots removed)
  /// so that the continued run appends exactly what the uninterrupted one wrote.
  RunOutput(std::string dir, const Scene& scene, const ParticleStore& store,
            std::vector<const Module*> modules, std::vector<std::size_t> probes, int dimension,
            bool progress, const CheckpointReader* resume = nullptr);
  ~RunOutput() override;

  void series(double t) override;
  void snapshot(double t) override;
  void progress(double t, long steps) override { progress_.update(t, steps); }
  void step_done(const SchedulerState& state) override;
  /// Writes the checkpoint of the run at `state` (every module's and the store's state must be
  /// that state's).
  void write_checkpoint(const SchedulerState& state);
  void write_summary(const RunSummary& r);
  /// Counters of what is not a module (the resident layer's launch and phase times), added
  /// after the modules' in summary.json.
  void add_counters(std::function<void(Sums&)> source) {
    counter_sources_.push_back(std::move(source));
  }
  const std::string& dir() const { return dir_; }

 private:
  void resume_from(const CheckpointReader& in);
  void write_master();
  void write_events();
  void check_energy(double t, const Sums& sums);
  std::string dir_;
  const Scene& scene_;
  const ParticleStore& store_;
  std::vector<const Module*> modules_;
  std::vector<std::function<void(Sums&)>> counter_sources_;
  std::vector<std::size_t> probes_;
  int dim_;
  std::FILE* probes_file_ = nullptr;
  std::vector<double> snapshot_times_;
  std::vector<std::size_t> events_written_;  ///< rows already written, per module
  double energy_rise_limit_ = 0.0;           ///< 0: no check
  bool have_energy_ = false;
  double energy0_ = 0.0, energy_scale_ = 0.0;
  double energy_low_ = 0.0, energy_gain_ = 0.0;  ///< lowest energy so far; largest rise above it
  ProgressLine progress_;
  CheckpointPolicy checkpoints_;
  bool snapshot_in_step_ = false;
};

/// Writes `text` to `path` atomically (temporary file, fsync, rename).
void write_file_atomically(const std::string& path, const std::string& text);

}  // namespace bubbly
