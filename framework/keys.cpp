#include "framework/keys.hpp"

#include <fmt/format.h>

#include <cmath>

namespace bubbly {

KeySpec KeySpec::real(std::string table, std::string name, std::string unit, std::string meaning) {
  KeySpec k;
  k.table = std::move(table);
  k.name = std::move(name);
  k.type = KeyType::real;
  k.unit = std::move(unit);
  k.meaning = std::move(meaning);
  return k;
}

KeySpec KeySpec::integer(std::string table, std::string name, std::string meaning) {
  KeySpec k = real(std::move(table), std::move(name), "", std::move(meaning));
  k.type = KeyType::integer;
  return k;
}

KeySpec KeySpec::boolean(std::string table, std::string name, std::string meaning) {
  KeySpec k = real(std::move(table), std::move(name), "", std::move(meaning));
  k.type = KeyType::boolean;
  return k;
}

KeySpec KeySpec::string(std::string table, std::string name, std::vector<std::string> choices,
                        std::string meaning) {
  KeySpec k = real(std::move(table), std::move(name), "", std::move(meaning));
  k.type = KeyType::string;
  k.choices = std::move(choices);
  return k;
}

KeySpec KeySpec::real_list(std::string table, std::string name, std::string unit,
                           std::string meaning) {
  KeySpec k = real(std::move(table), std::move(name), std::move(unit), std::move(meaning));
  k.type = KeyType::real_list;
  return k;
}

KeySpec KeySpec::string_list(std::string table, std::string name, std::vector<std::string> choices,
                             std::string meaning) {
  KeySpec k = string(std::move(table), std::move(name), std::move(choices), std::move(meaning));
  k.type = KeyType::string_list;
  return k;
}

std::string KeySpec::type_name() const {
  switch (type) {
    case KeyType::real:
      return "number";
    case KeyType::integer:
      return "integer";
    case KeyType::boolean:
      return "boolean";
    case KeyType::string:
      return "string";
    case KeyType::real_list:
      return "list of numbers";
    case KeyType::number_or_list:
      return "number or list of numbers";
    case KeyType::string_list:
      return "list of strings";
  }
  return "?";
}

std::string KeySpec::range_text() const {
  if (type == KeyType::string || type == KeyType::string_list) {
    if (choices.empty()) return "";
    std::string s;
    for (const auto& c : choices) s += (s.empty() ? "" : ", ") + fmt::format("\"{}\"", c);
    return (type == KeyType::string ? "one of " : "each one of ") + s;
  }
  if (type == KeyType::boolean) return "";
  const bool lo = std::isfinite(min), hi = std::isfinite(max);
  if (!lo && !hi) return "";
  return fmt::format("{}{}, {}{}", min_exclusive || !lo ? "(" : "[",
                     lo ? fmt::format("{:g}", min) : "-inf", hi ? fmt::format("{:g}", max) : "inf",
                     max_exclusive || !hi ? ")" : "]");
}

std::string KeySpec::expectation() const {
  std::string s = "a " + type_name();
  const std::string r = range_text();
  if (!r.empty())
    s += (type == KeyType::string || type == KeyType::string_list ? ", " : " in ") + r;
  if (!unit.empty()) s += ", in " + unit;
  return s;
}

std::string KeySpec::default_text() const {
  if (!default_value) return "required";
  struct Visitor {
    std::string operator()(double v) const { return fmt::format("{:g}", v); }
    std::string operator()(long v) const { return fmt::format("{}", v); }
    std::string operator()(bool v) const { return v ? "true" : "false"; }
    std::string operator()(const std::string& v) const { return fmt::format("\"{}\"", v); }
    std::string operator()(const std::vector<double>& v) const {
      return fmt::format("[{:g}]", fmt::join(v, ", "));
    }
    std::string operator()(const std::vector<std::string>& v) const {
      std::string s;
      for (const auto& e : v) s += (s.empty() ? "" : ", ") + fmt::format("\"{}\"", e);
      return "[" + s + "]";
    }
  };
  return std::visit(Visitor{}, *default_value);
}

std::string KeySpec::check_number(double v) const {
  if (!std::isfinite(v)) return fmt::format("expected {}, got {}", expectation(), v);
  const bool low = min_exclusive ? v <= min : v < min;
  const bool high = max_exclusive ? v >= max : v > max;
  if (low || high) return fmt::format("expected {}, got {:g}", expectation(), v);
  return "";
}

std::string KeySpec::check_string(const std::string& s) const {
  if (choices.empty()) return "";
  for (const auto& c : choices)
    if (c == s) return "";
  return fmt::format("expected {}, got \"{}\"", expectation(), s);
}

}  // namespace bubbly
