#pragma once
// The splitting scheduler: owns the time loop. Each step it asks every operator for its stable
// step (the CFL controller), lands exactly on output times, composes the operators with Lie
// (A B) or Strang (A/2 B A/2) splitting, and tells the observer what happened.
#include <string>
#include <vector>

#include "framework/module.hpp"

namespace bubbly {

struct SchedulerSettings {
  double t_end = 0.0;
  std::vector<double> times;  ///< snapshot times, sorted
  double dt_out = 0.0;        ///< series interval; 0: no series
  std::string splitting = "lie";
  long max_steps = -1;                ///< stop after this many steps (benchmarks); -1: until t_end
  double first_step_fraction = 1e-3;  ///< first step, as a fraction of the stable one
  double max_growth = 1.1;            ///< largest ratio of one step to the one before
  /// Land on output times by dividing what is left of the interval into equal steps, rather
  /// than shortening the last two: the steps then stay nearly constant. A scheme with no
  /// damping of its shortest waves needs it (the grid, docs/grid-solver.md): a periodic
  /// modulation of the step pumps energy into them.
  bool even_steps = false;
};

/// Where the loop stands: all a restarted run needs of the scheduler (with the settings).
struct SchedulerState {
  double t0 = 0.0;                ///< start of the run: the series times are t0 + k dt_out
  double t = 0.0;                 ///< time reached
  double last_dt = 0.0;           ///< the last step (the growth limiter's reference)
  long steps = 0;                 ///< steps taken since t0
  std::size_t next_snapshot = 0;  ///< index into the sorted times of the next snapshot
  long series_index = 0;          ///< k of the next series time t0 + k dt_out
};

class Observer {
 public:
  virtual ~Observer() = default;
  virtual void series(double /*t*/) {}
  virtual void snapshot(double /*t*/) {}
  virtual void progress(double /*t*/, long /*steps*/) {}
  /// After every step, once its output is written: a consistent state to checkpoint.
  virtual void step_done(const SchedulerState& /*state*/) {}
};

struct StepRule;  // solvers/step_rule.hpp

/// One object that takes many steps at once, in place of the operators (the whole coupled
/// step resident on a GPU): the scheduler gives it the next output time and it takes the
/// scheduler's own steps (solvers/step_rule.hpp) up to it.
class Stepper {
 public:
  struct Clock {
    double t, last_dt;
    long steps;
  };
  virtual ~Stepper() = default;
  /// Takes steps from clock.t until one lands on `target`, clock.steps reaches max_steps
  /// (< 0: no limit) or clock.t reaches t_stop; updates the clock. Throws RunFailure as the
  /// operators' checks would, with the clock at the start of the step that failed.
  virtual void run_to(double target, double t_stop, long max_steps, const StepRule& rule,
                      Clock& clock) = 0;
  /// The fields brought to the end state for output (the operators' synchronise()).
  virtual void synchronise() = 0;
  /// Said just before synchronise() where the scheduler's next call will be run_to with these
  /// arguments and the clock as it stands: a stepper may start those steps as soon as it has
  /// taken the fields, so that they run while the output is written. No other call comes in
  /// between. Ignoring it is always right.
  virtual void continue_to(double /*target*/, double /*t_stop*/, long /*max_steps*/,
                           const StepRule& /*rule*/) {}
};

class Scheduler {
 public:
  Scheduler(SchedulerSettings settings, std::vector<Operator*> operators);
  /// Steps are taken by `stepper` (not owned; null: by the operators).
  void set_stepper(Stepper* stepper) { stepper_ = stepper; }

  /// Runs from t0 to t_end (or max_steps); throws RunFailure from an operator's checks.
  void run(double t0, Observer* observer);
  /// Continues a run from `state` (a checkpoint's, the operators restored with it) exactly as
  /// the run that reached it would have gone on.
  void resume(const SchedulerState& state, Observer* observer);
  long steps() const { return st_.steps; }
  double time() const { return st_.t; }
  double last_step() const { return st_.last_dt; }
  const SchedulerState& state() const { return st_; }
  const SchedulerSettings& settings() const { return s_; }

 private:
  void step(double dt);
  void loop(Observer* observer);
  /// Series and snapshots due at the current time, then progress; whether it synchronised
  /// the fields (an output was due and an observer takes it).
  bool emit(Observer* observer);
  /// The fields brought up to date for output: the stepper's or the operators'.
  void synchronise();
  /// The next output time (or t_end).
  double next_target() const;
  /// Whether the time loop takes another step (t_end and max_steps not reached).
  bool continues() const;
  StepRule step_rule() const;
  double series_time(long k) const { return st_.t0 + static_cast<double>(k) * s_.dt_out; }
  SchedulerSettings s_;
  std::vector<Operator*> ops_;
  Stepper* stepper_ = nullptr;
  SchedulerState st_;
  double same_time_ = 0.0;
};

}  // namespace bubbly
