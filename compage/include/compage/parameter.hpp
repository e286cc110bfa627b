#pragma once
/// @file parameter.hpp
/// @brief Typed parameters that a component declares and an .ini section sets.

#include <chrono>
#include <cstdint>
#include <initializer_list>
#include <map>
#include <optional>
#include <string>
#include <string_view>
#include <type_traits>
#include <typeinfo>
#include <utility>
#include <variant>
#include <vector>

#include "compage/error.hpp"

namespace compage {

/// Durations are written with a unit in the .ini (`250ms`, `1.5s`, `20us`, `2min`).
using Duration = std::chrono::nanoseconds;

/// @brief The type of a parameter.
enum class ParameterType {
  boolean,       ///< true/false, yes/no, on/off, 1/0
  integer,       ///< 64-bit signed, decimal or 0x-hex
  real,          ///< double
  string,        ///< text; optionally in double quotes
  duration,      ///< number + unit: ns, us, ms, s, min, h
  integer_list,  ///< comma-separated integers
  real_list,     ///< comma-separated reals
  string_list,   ///< comma-separated strings
};

/// @brief Name of a type as written in docs and error messages ("integer", "duration", ...).
const char* to_string(ParameterType type) noexcept;

using IntegerList = std::vector<std::int64_t>;
using RealList = std::vector<double>;
using StringList = std::vector<std::string>;

/// @brief A parameter value of any of the supported types.
using Value = std::variant<bool, std::int64_t, double, std::string, Duration, IntegerList, RealList,
                           StringList>;

/// @brief Writes a value the way the .ini reads it back (`250ms`, `1, 2, 3`, `true`).
std::string format_value(const Value& value);

/// @brief Declaration of one parameter: name, type, default, description, constraints.
///
/// Built with the static factories and refined with the chainable setters:
/// @code
///   Parameter::integer("count", 0, "messages to send, 0 = forever").min(0)
///   Parameter::string("mode", "fast", "processing mode").choices({"fast", "exact"})
///   Parameter::duration("timeout", std::chrono::milliseconds(100), "reply timeout")
///   Parameter::string("file", "", "input file").required()
/// @endcode
/// Thread-safety: a value type; const access from several threads is safe.
class Parameter {
 public:
  static Parameter boolean(std::string name, bool default_value, std::string description);
  static Parameter integer(std::string name, std::int64_t default_value, std::string description);
  static Parameter real(std::string name, double default_value, std::string description);
  static Parameter string(std::string name, std::string default_value, std::string description);
  static Parameter duration(std::string name, Duration default_value, std::string description);
  static Parameter integers(std::string name, IntegerList default_value, std::string description);
  static Parameter reals(std::string name, RealList default_value, std::string description);
  static Parameter strings(std::string name, StringList default_value, std::string description);

  /// Lower bound (inclusive) for numbers, durations (in seconds) and each list element.
  Parameter& min(double lower);
  /// Upper bound (inclusive) for numbers, durations (in seconds) and each list element.
  Parameter& max(double upper);
  Parameter& range(double lower, double upper) { return min(lower).max(upper); }
  /// Allowed values of a string or of each element of a string list.
  Parameter& choices(std::vector<std::string> allowed);
  /// The .ini must set this parameter; the default is only shown as an example.
  Parameter& required();

  const std::string& name() const noexcept { return name_; }
  ParameterType type() const noexcept { return type_; }
  const Value& default_value() const noexcept { return default_; }
  const std::string& description() const noexcept { return description_; }
  std::optional<double> lower() const noexcept { return min_; }
  std::optional<double> upper() const noexcept { return max_; }
  const std::vector<std::string>& allowed() const noexcept { return choices_; }
  bool is_required() const noexcept { return required_; }

  /// @brief Parses text from an .ini value into this parameter's type and checks constraints.
  /// @throws Error with a message that names the problem (the caller adds file:line and key).
  Value parse(std::string_view text) const;
  /// @brief Checks a value of the right type against range and choices.
  /// @throws Error describing the violated constraint.
  void check(const Value& value) const;
  /// @brief One line describing type and constraints, e.g. "integer, 0..100".
  std::string constraint_summary() const;

 private:
  Parameter(std::string name, ParameterType type, Value default_value, std::string description);
  std::string name_;
  ParameterType type_;
  Value default_;
  std::string description_;
  std::optional<double> min_;
  std::optional<double> max_;
  std::vector<std::string> choices_;
  bool required_ = false;
};

/// @brief The parameters a component declares.
using Schema = std::vector<Parameter>;

namespace detail {
template <class T>
inline constexpr bool is_integral_parameter_v =
    std::is_integral_v<T> && !std::is_same_v<T, bool>;
[[noreturn]] void throw_parameter_type_error(std::string_view name, const char* requested,
                                             const Value& actual);
[[noreturn]] void throw_parameter_range_error(std::string_view name, std::int64_t value,
                                              const char* requested);
}  // namespace detail

/// @brief The validated values of one instance, one per declared parameter.
///
/// Thread-safety: immutable once the system starts; const access from any thread is safe.
class ParameterSet {
 public:
  void set(std::string name, Value value) { values_[std::move(name)] = std::move(value); }
  bool contains(std::string_view name) const { return values_.find(name) != values_.end(); }
  /// @throws Error if the parameter is not declared (a programming error in the component).
  const Value& value(std::string_view name) const;

  /// @brief Typed access. Integers convert to any integral type, with a range check;
  /// durations convert to any std::chrono::duration.
  /// @throws Error if the parameter is missing or has another type.
  template <class T>
  T get(std::string_view name) const {
    const Value& v = value(name);
    if constexpr (detail::is_integral_parameter_v<T>) {
      const auto* p = std::get_if<std::int64_t>(&v);
      if (p == nullptr) detail::throw_parameter_type_error(name, "integer", v);
      if (!std::in_range<T>(*p)) detail::throw_parameter_range_error(name, *p, typeid(T).name());
      return static_cast<T>(*p);
    } else if constexpr (std::is_floating_point_v<T>) {
      const auto* p = std::get_if<double>(&v);
      if (p == nullptr) detail::throw_parameter_type_error(name, "real", v);
      return static_cast<T>(*p);
    } else if constexpr (requires { typename T::rep; typename T::period; }) {
      const auto* p = std::get_if<Duration>(&v);
      if (p == nullptr) detail::throw_parameter_type_error(name, "duration", v);
      return std::chrono::duration_cast<T>(*p);
    } else {
      const auto* p = std::get_if<T>(&v);
      if (p == nullptr) detail::throw_parameter_type_error(name, typeid(T).name(), v);
      return *p;
    }
  }

  const std::map<std::string, Value, std::less<>>& values() const noexcept { return values_; }

 private:
  std::map<std::string, Value, std::less<>> values_;
};

}  // namespace compage
