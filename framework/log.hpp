#pragma once
// Logging through fmt to a stream the caller owns (stderr by default). One Log object is made
// by the front end and passed down; there is no global logger.
#include <fmt/core.h>

#include <cstdio>

namespace bubbly {

class Log {
 public:
  enum class Level { quiet = 0, warning = 1, info = 2, debug = 3 };

  explicit Log(Level level = Level::info, std::FILE* stream = stderr)
      : level_(level), stream_(stream) {}

  Level level() const { return level_; }

  template <typename... Args>
  void info(fmt::format_string<Args...> f, Args&&... args) const {
    emit(Level::info, "", f, std::forward<Args>(args)...);
  }
  template <typename... Args>
  void warn(fmt::format_string<Args...> f, Args&&... args) const {
    emit(Level::warning, "warning: ", f, std::forward<Args>(args)...);
  }
  template <typename... Args>
  void debug(fmt::format_string<Args...> f, Args&&... args) const {
    emit(Level::debug, "debug: ", f, std::forward<Args>(args)...);
  }
  /// Errors are always printed, whatever the level.
  template <typename... Args>
  void error(fmt::format_string<Args...> f, Args&&... args) const {
    fmt::print(stream_, "error: ");
    fmt::print(stream_, f, std::forward<Args>(args)...);
    fmt::print(stream_, "\n");
    std::fflush(stream_);
  }

 private:
  template <typename... Args>
  void emit(Level at, const char* prefix, fmt::format_string<Args...> f, Args&&... args) const {
    if (static_cast<int>(level_) < static_cast<int>(at)) return;
    fmt::print(stream_, "{}", prefix);
    fmt::print(stream_, f, std::forward<Args>(args)...);
    fmt::print(stream_, "\n");
    std::fflush(stream_);
  }

  Level level_;
  std::FILE* stream_;
};

}  // namespace bubbly
