#pragma once
// A one-line progress report on a terminal: simulated time, percent, steps/s, ETA. Silent
// when asked to be or when the stream is not a terminal; redrawn at most a few times a second.
#include <chrono>
#include <cstdio>

namespace bubbly {

class ProgressLine {
 public:
  ProgressLine(double t0, double t_end, bool enabled, std::FILE* stream = stderr);
  ~ProgressLine();
  void update(double t, long steps);
  void finish();

 private:
  using Clock = std::chrono::steady_clock;
  double t0_, t_end_;
  bool enabled_, drawn_ = false;
  std::FILE* stream_;
  Clock::time_point start_, last_;
};

}  // namespace bubbly
