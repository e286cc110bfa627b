#include "compage/parameter.hpp"

#include <cctype>
#include <charconv>
#include <cmath>
#include <limits>

#include <fmt/format.h>

#include <icom/error.hpp>
#include <icom/units.hpp>

#include "text.hpp"

namespace compage {
namespace {

using detail::trim;

std::int64_t parse_integer(std::string_view text) {
  text = trim(text);
  std::string_view digits = text;
  bool negative = false;
  if (!digits.empty() && (digits.front() == '-' || digits.front() == '+')) {
    negative = digits.front() == '-';
    digits.remove_prefix(1);
  }
  int base = 10;
  if (digits.size() > 2 && digits[0] == '0' && (digits[1] == 'x' || digits[1] == 'X')) {
    base = 16;
    digits.remove_prefix(2);
  }
  if (digits.empty()) throw Error(fmt::format("'{}' is not an integer", text));
  std::uint64_t magnitude = 0;
  const auto [end, ec] = std::from_chars(digits.data(), digits.data() + digits.size(), magnitude, base);
  if (ec == std::errc::result_out_of_range) {
    throw Error(fmt::format("'{}' is out of range of a 64-bit integer", text));
  }
  if (ec != std::errc{} || end != digits.data() + digits.size()) {
    throw Error(fmt::format("'{}' is not an integer", text));
  }
  constexpr auto max_positive = static_cast<std::uint64_t>(std::numeric_limits<std::int64_t>::max());
  if (negative) {
    if (magnitude > max_positive + 1) throw Error(fmt::format("'{}' is out of range of a 64-bit integer", text));
    return magnitude == max_positive + 1 ? std::numeric_limits<std::int64_t>::min()
                                         : -static_cast<std::int64_t>(magnitude);
  }
  if (magnitude > max_positive) throw Error(fmt::format("'{}' is out of range of a 64-bit integer", text));
  return static_cast<std::int64_t>(magnitude);
}

double parse_real(std::string_view text) {
  text = trim(text);
  std::string_view number = text;
  if (!number.empty() && number.front() == '+') number.remove_prefix(1);
  double value = 0;
  const auto [end, ec] = std::from_chars(number.data(), number.data() + number.size(), value);
  if (ec != std::errc{} || end != number.data() + number.size() || number.empty()) {
    throw Error(fmt::format("'{}' is not a number", text));
  }
  if (!std::isfinite(value)) throw Error(fmt::format("'{}' is not a finite number", text));
  return value;
}

bool parse_boolean(std::string_view text) {
  const std::string word = detail::to_lower(trim(text));
  if (word == "true" || word == "yes" || word == "on" || word == "1") return true;
  if (word == "false" || word == "no" || word == "off" || word == "0") return false;
  throw Error(fmt::format("'{}' is not a boolean (use true/false, yes/no, on/off or 1/0)", trim(text)));
}

std::string parse_string(std::string_view text) {
  text = trim(text);
  if (!text.empty() && text.front() == '"') {
    if (text.size() < 2 || text.back() != '"') {
      throw Error(
          fmt::format("{} has an unterminated quote (close it with \" at the end of the value)", text));
    }
    text = text.substr(1, text.size() - 2);
  }
  return std::string(text);
}

// The grammar of durations is icom's (icom/units.hpp): one for every key of an .ini file.
Duration parse_duration(std::string_view text) {
  try {
    return icom::parse_duration(text);
  } catch (const icom::Error& e) {
    throw Error(e.what());
  }
}

template <class T, class Parse>
std::vector<T> parse_list(std::string_view text, Parse parse) {
  std::vector<T> out;
  const auto items = detail::split_list(text);
  for (std::size_t i = 0; i < items.size(); ++i) {
    if (items[i].empty()) throw Error(fmt::format("element {} of the list is empty", i + 1));
    try {
      out.push_back(parse(items[i]));
    } catch (const Error& e) {
      throw Error(fmt::format("element {} of the list: {}", i + 1, e.what()));
    }
  }
  return out;
}

std::string format_double(double value) {
  char buffer[64];
  const auto [end, ec] = std::to_chars(buffer, buffer + sizeof buffer, value);
  std::string out(buffer, ec == std::errc{} ? end : buffer);
  return out;
}

std::string format_duration(Duration d) {
  const std::int64_t ns = d.count();
  if (ns == 0) return "0s";
  struct Step {
    std::int64_t factor;
    const char* unit;
  };
  constexpr Step steps[] = {{3'600'000'000'000, "h"}, {60'000'000'000, "min"}, {1'000'000'000, "s"},
                            {1'000'000, "ms"},         {1'000, "us"},           {1, "ns"}};
  for (const auto& step : steps) {
    if (ns % step.factor == 0) return fmt::format("{}{}", ns / step.factor, step.unit);
  }
  return fmt::format("{}ns", ns);
}

std::string format_string(const std::string& s) {
  // Quoted when reading it back would otherwise trim it or strip quotes of its own.
  const auto is_space = [](char c) { return std::isspace(static_cast<unsigned char>(c)) != 0; };
  const bool needs_quotes = s.empty() || is_space(s.front()) || is_space(s.back()) ||
                            s.find(';') != std::string::npos || s.find('#') == 0 || s.front() == '"';
  return needs_quotes ? "\"" + s + "\"" : s;
}

std::string bound_text(ParameterType type, double bound) {
  if (type == ParameterType::duration) {
    return format_duration(Duration(static_cast<std::int64_t>(std::llround(bound * 1e9))));
  }
  return format_double(bound);
}

}  // namespace

const char* to_string(ParameterType type) noexcept {
  switch (type) {
    case ParameterType::boolean: return "boolean";
    case ParameterType::integer: return "integer";
    case ParameterType::real: return "real";
    case ParameterType::string: return "string";
    case ParameterType::duration: return "duration";
    case ParameterType::integer_list: return "integer list";
    case ParameterType::real_list: return "real list";
    case ParameterType::string_list: return "string list";
  }
  return "?";
}

std::string format_value(const Value& value) {
  return std::visit(
      [](const auto& v) -> std::string {
        using T = std::decay_t<decltype(v)>;
        if constexpr (std::is_same_v<T, bool>) {
          return v ? "true" : "false";
        } else if constexpr (std::is_same_v<T, std::int64_t>) {
          return std::to_string(v);
        } else if constexpr (std::is_same_v<T, double>) {
          return format_double(v);
        } else if constexpr (std::is_same_v<T, std::string>) {
          return format_string(v);
        } else if constexpr (std::is_same_v<T, Duration>) {
          return format_duration(v);
        } else {
          std::vector<std::string> parts;
          for (const auto& element : v) parts.push_back(format_value(Value(element)));
          return detail::join(parts, ", ");
        }
      },
      value);
}

Parameter::Parameter(std::string name, ParameterType type, Value default_value, std::string description)
    : name_(std::move(name)), type_(type), default_(std::move(default_value)), description_(std::move(description)) {}

Parameter Parameter::boolean(std::string name, bool v, std::string d) {
  return {std::move(name), ParameterType::boolean, v, std::move(d)};
}
Parameter Parameter::integer(std::string name, std::int64_t v, std::string d) {
  return {std::move(name), ParameterType::integer, v, std::move(d)};
}
Parameter Parameter::real(std::string name, double v, std::string d) {
  return {std::move(name), ParameterType::real, v, std::move(d)};
}
Parameter Parameter::string(std::string name, std::string v, std::string d) {
  return {std::move(name), ParameterType::string, std::move(v), std::move(d)};
}
Parameter Parameter::duration(std::string name, Duration v, std::string d) {
  return {std::move(name), ParameterType::duration, v, std::move(d)};
}
Parameter Parameter::integers(std::string name, IntegerList v, std::string d) {
  return {std::move(name), ParameterType::integer_list, std::move(v), std::move(d)};
}
Parameter Parameter::reals(std::string name, RealList v, std::string d) {
  return {std::move(name), ParameterType::real_list, std::move(v), std::move(d)};
}
Parameter Parameter::strings(std::string name, StringList v, std::string d) {
  return {std::move(name), ParameterType::string_list, std::move(v), std::move(d)};
}

Parameter& Parameter::min(double lower) {
  min_ = lower;
  return *this;
}
Parameter& Parameter::max(double upper) {
  max_ = upper;
  return *this;
}
Parameter& Parameter::choices(std::vector<std::string> allowed) {
  choices_ = std::move(allowed);
  return *this;
}
Parameter& Parameter::required() {
  required_ = true;
  return *this;
}

Value Parameter::parse(std::string_view text) const {
  Value value;
  switch (type_) {
    case ParameterType::boolean: value = parse_boolean(text); break;
    case ParameterType::integer: value = parse_integer(text); break;
    case ParameterType::real: value = parse_real(text); break;
    case ParameterType::string: value = parse_string(text); break;
    case ParameterType::duration: value = parse_duration(text); break;
    case ParameterType::integer_list: value = parse_list<std::int64_t>(text, parse_integer); break;
    case ParameterType::real_list: value = parse_list<double>(text, parse_real); break;
    case ParameterType::string_list: value = parse_list<std::string>(text, parse_string); break;
  }
  check(value);
  return value;
}

void Parameter::check(const Value& value) const {
  const auto check_number = [this](double v, const std::string& shown) {
    if (min_ && v < *min_) {
      throw Error(fmt::format("{} is below the minimum {}{}", shown, bound_text(type_, *min_),
                              max_ ? fmt::format(" (range {}..{})", bound_text(type_, *min_), bound_text(type_, *max_)) : ""));
    }
    if (max_ && v > *max_) {
      throw Error(fmt::format("{} is above the maximum {}{}", shown, bound_text(type_, *max_),
                              min_ ? fmt::format(" (range {}..{})", bound_text(type_, *min_), bound_text(type_, *max_)) : ""));
    }
  };
  const auto check_choice = [this](const std::string& v) {
    if (choices_.empty()) return;
    for (const auto& c : choices_) {
      if (c == v) return;
    }
    throw Error(fmt::format("'{}' is not one of: {}{}", v, detail::join(choices_, ", "),
                            detail::did_you_mean(v, choices_)));
  };
  std::visit(
      [&](const auto& v) {
        using T = std::decay_t<decltype(v)>;
        if constexpr (std::is_same_v<T, std::int64_t>) {
          check_number(static_cast<double>(v), std::to_string(v));
        } else if constexpr (std::is_same_v<T, double>) {
          check_number(v, format_double(v));
        } else if constexpr (std::is_same_v<T, Duration>) {
          check_number(static_cast<double>(v.count()) * 1e-9, format_duration(v));
        } else if constexpr (std::is_same_v<T, std::string>) {
          check_choice(v);
        } else if constexpr (std::is_same_v<T, IntegerList>) {
          for (auto e : v) check_number(static_cast<double>(e), std::to_string(e));
        } else if constexpr (std::is_same_v<T, RealList>) {
          for (auto e : v) check_number(e, format_double(e));
        } else if constexpr (std::is_same_v<T, StringList>) {
          for (const auto& e : v) check_choice(e);
        }
      },
      value);
}

std::string Parameter::constraint_summary() const {
  std::string out = to_string(type_);
  if (min_ && max_) {
    out += fmt::format(", {}..{}", bound_text(type_, *min_), bound_text(type_, *max_));
  } else if (min_) {
    out += fmt::format(", >= {}", bound_text(type_, *min_));
  } else if (max_) {
    out += fmt::format(", <= {}", bound_text(type_, *max_));
  }
  if (!choices_.empty()) out += ", one of: " + detail::join(choices_, ", ");
  if (required_) out += ", required";
  return out;
}

const Value& ParameterSet::value(std::string_view name) const {
  const auto it = values_.find(name);
  if (it == values_.end()) {
    throw Error(fmt::format("parameter '{}' is not declared by this component", name));
  }
  return it->second;
}

namespace detail {
void throw_parameter_type_error(std::string_view name, const char* requested, const Value& actual) {
  static constexpr const char* names[] = {"boolean",  "integer",      "real",      "string",
                                          "duration", "integer list", "real list", "string list"};
  throw Error(fmt::format("parameter '{}' is a {}, not a {}", name, names[actual.index()], requested));
}
void throw_parameter_range_error(std::string_view name, std::int64_t value, const char* requested) {
  throw Error(fmt::format("parameter '{}' = {} does not fit in {}", name, value, requested));
}
}  // namespace detail

}  // namespace compage
