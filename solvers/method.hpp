#pragma once
// Integrator selection by name (the scene key `integrator`): the name is parsed once, and the
// batch dispatches on the kind once per call (solvers/batch.hpp), never per system. Host only.
#include <array>
#include <optional>
#include <stdexcept>
#include <string>
#include <string_view>

namespace bubbly::ode {

enum class Method { dopri5, rosenbrock, cvode, rk4 };

struct MethodEntry {
  std::string_view name;
  Method method;
  bool adaptive;     ///< false: fixed step (StepControl::fixed_step or the per-system h)
  bool device_safe;  ///< the single-system integrator runs in CUDA device code
};

inline constexpr std::array<MethodEntry, 4> method_table{{
    {"dopri5", Method::dopri5, true, true},
    {"rosenbrock", Method::rosenbrock, true, true},
    {"cvode", Method::cvode, true, false},
    {"rk4", Method::rk4, false, true},
}};

inline const MethodEntry& method_entry(Method m) {
  for (const auto& e : method_table)
    if (e.method == m) return e;
  throw std::logic_error("bubbly::ode: Method value outside method_table");
}

inline std::string_view method_name(Method m) { return method_entry(m).name; }

/// The method called `name`, or nothing.
inline std::optional<Method> find_method(std::string_view name) {
  for (const auto& e : method_table)
    if (e.name == name) return e.method;
  return std::nullopt;
}

/// Comma-separated list of the known names, for messages.
inline std::string method_names() {
  std::string s;
  for (const auto& e : method_table) {
    if (!s.empty()) s += ", ";
    s += e.name;
  }
  return s;
}

/// The method called `name`; throws std::invalid_argument naming the known ones otherwise.
inline Method parse_method(std::string_view name) {
  if (auto m = find_method(name)) return *m;
  throw std::invalid_argument("unknown integrator \"" + std::string(name) +
                              "\" (expected one of: " + method_names() + ")");
}

}  // namespace bubbly::ode
