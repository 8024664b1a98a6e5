#include "framework/scheduler.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

#include "framework/errors.hpp"
#include "solvers/step_rule.hpp"

namespace bubbly {

Scheduler::Scheduler(SchedulerSettings settings, std::vector<Operator*> operators)
    : s_(std::move(settings)), ops_(std::move(operators)) {
  std::sort(s_.times.begin(), s_.times.end());
}

void Scheduler::step(double dt) {
  if (s_.splitting == "strang" && ops_.size() > 1) {
    const std::size_t last = ops_.size() - 1;
    for (std::size_t k = 0; k < last; ++k) ops_[k]->advance(st_.t, 0.5 * dt);
    ops_[last]->advance(st_.t, dt);
    for (std::size_t k = last; k-- > 0;) ops_[k]->advance(st_.t + 0.5 * dt, 0.5 * dt);
  } else {
    for (auto* op : ops_) op->advance(st_.t, dt);
  }
}

void Scheduler::synchronise() {
  if (stepper_)
    stepper_->synchronise();
  else {
    for (auto* op : ops_) op->synchronise();
    for (auto* op : ops_) op->after_synchronise();
  }
}

double Scheduler::next_target() const {
  double target = s_.t_end;
  if (st_.next_snapshot < s_.times.size()) target = std::min(target, s_.times[st_.next_snapshot]);
  if (s_.dt_out > 0) target = std::min(target, series_time(st_.series_index));
  return target;
}

bool Scheduler::emit(Observer* observer) {
  // The step sequence must not depend on whether anyone is watching: indices advance and
  // steps land on output times with or without an observer.
  const double reached = st_.t + same_time_;
  const bool series_due = s_.dt_out > 0 && reached >= series_time(st_.series_index);
  const std::size_t first_snapshot = st_.next_snapshot;
  if (series_due)
    while (series_time(st_.series_index) <= reached) ++st_.series_index;
  while (st_.next_snapshot < s_.times.size() && s_.times[st_.next_snapshot] <= reached)
    ++st_.next_snapshot;
  const bool due = series_due || st_.next_snapshot > first_snapshot;
  if (due && observer) {
    // The indices stand as the next call of run_to will find them: a stepper told its
    // arguments may take those steps while the output below is written.
    if (stepper_ && continues())
      stepper_->continue_to(next_target(), s_.t_end - same_time_, s_.max_steps, step_rule());
    synchronise();
  }
  if (observer) {
    if (series_due) observer->series(st_.t);
    for (std::size_t k = first_snapshot; k < st_.next_snapshot; ++k) observer->snapshot(st_.t);
    observer->progress(st_.t, st_.steps);
  }
  return due && observer;
}

bool Scheduler::continues() const {
  return st_.t < s_.t_end - same_time_ && (s_.max_steps < 0 || st_.steps < s_.max_steps);
}

StepRule Scheduler::step_rule() const {
  return {s_.first_step_fraction, s_.max_growth, s_.even_steps};
}

void Scheduler::run(double t0, Observer* observer) {
  st_ = SchedulerState{};
  st_.t0 = st_.t = t0;
  while (st_.next_snapshot < s_.times.size() && s_.times[st_.next_snapshot] < t0)
    ++st_.next_snapshot;
  // Output times computed two ways (k dt_out, a listed time) differ by round-off; within this
  // they are one time, or the loop would take a step of 1e-21 s to go from one to the other.
  same_time_ = 1e-12 * std::max(std::abs(s_.t_end), std::abs(t0));
  emit(observer);
  loop(observer);
}

void Scheduler::resume(const SchedulerState& state, Observer* observer) {
  st_ = state;
  same_time_ = 1e-12 * std::max(std::abs(s_.t_end), std::abs(st_.t0));
  loop(observer);
}

void Scheduler::loop(Observer* observer) {
  const StepRule rule = step_rule();
  if (stepper_) {
    // The stepper takes the same steps, many at a time: up to the next output time each call.
    while (continues()) {
      Stepper::Clock clock{st_.t, st_.last_dt, st_.steps};
      const auto adopt = [&] {
        st_.t = clock.t;
        st_.last_dt = clock.last_dt;
        st_.steps = clock.steps;
      };
      try {
        stepper_->run_to(next_target(), s_.t_end - same_time_, s_.max_steps, rule, clock);
      } catch (const RunFailure&) {
        // The steps taken before the failure count, as the operators' loop counts them:
        // summary.json's steps and t_reached are the same whichever takes the steps.
        adopt();
        throw;
      }
      adopt();
      // A checkpoint only where the output synchronised the fields (every return but the
      // last at max_steps is at an output time).
      if (emit(observer)) observer->step_done(st_);
    }
    synchronise();
    return;
  }
  while (continues()) {
    double stable = std::numeric_limits<double>::infinity();
    for (auto* op : ops_) stable = std::min(stable, op->stable_step());
    // An impulsive start (a pressure jump at t0) is not resolved by the CFL step: start far
    // below it and let the step grow by a bounded factor, as it also does after any sudden
    // drop of the stable step. Land exactly on the next output time (solvers/step_rule.hpp).
    const double target = next_target();
    const NextStep next = next_step(rule, stable, st_.t, target, st_.steps, st_.last_dt);
    step(next.dt);
    st_.t = next.lands ? target : st_.t + next.dt;
    st_.last_dt = next.dt;
    ++st_.steps;
    for (auto* op : ops_) op->finish_step(st_.t);
    emit(observer);
    if (observer) observer->step_done(st_);
  }
  synchronise();
}

}  // namespace bubbly
