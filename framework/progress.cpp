#include "framework/progress.hpp"

#include <fmt/core.h>
#include <unistd.h>

namespace bubbly {

ProgressLine::ProgressLine(double t0, double t_end, bool enabled, std::FILE* stream)
    : t0_(t0),
      t_end_(t_end),
      enabled_(enabled && isatty(fileno(stream))),
      stream_(stream),
      start_(Clock::now()),
      last_(start_) {}

ProgressLine::~ProgressLine() { finish(); }

void ProgressLine::update(double t, long steps) {
  if (!enabled_) return;
  const auto now = Clock::now();
  if (now - last_ < std::chrono::milliseconds(200)) return;
  last_ = now;
  const double wall = std::chrono::duration<double>(now - start_).count();
  const double frac = t_end_ > t0_ ? (t - t0_) / (t_end_ - t0_) : 1.0;
  const double eta = frac > 0 ? wall * (1.0 - frac) / frac : 0.0;
  fmt::print(stream_, "\r  t = {:.4e} s  {:5.1f}%  {:9.0f} steps/s  ETA {:6.1f} s ", t,
             100.0 * frac, wall > 0 ? static_cast<double>(steps) / wall : 0.0, eta);
  std::fflush(stream_);
  drawn_ = true;
}

void ProgressLine::finish() {
  if (drawn_) fmt::print(stream_, "\n");
  drawn_ = false;
}

}  // namespace bubbly
