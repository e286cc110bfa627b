#include "icom/units.hpp"

#include <array>
#include <cctype>
#include <charconv>
#include <cmath>
#include <cstdint>
#include <limits>
#include <string>
#include <utility>

#include "icom/error.hpp"

namespace icom {
namespace {

std::string_view trim(std::string_view text) {
  while (!text.empty() && std::isspace(static_cast<unsigned char>(text.front()))) text.remove_prefix(1);
  while (!text.empty() && std::isspace(static_cast<unsigned char>(text.back()))) text.remove_suffix(1);
  return text;
}

std::string quoted(std::string_view text) {
  return "'" + std::string(text) + "'";
}

bool is_digit(char c) {
  return std::isdigit(static_cast<unsigned char>(c)) != 0;
}

// Where the number at the front of `text` ends: digits, '.', signs and an exponent. 'e'
// belongs to an exponent only when a digit or sign follows ("1e3s"), not to a unit.
std::size_t number_end(std::string_view text) {
  std::size_t end = 0;
  while (end < text.size()) {
    const char c = text[end];
    const bool exponent = c == 'e' || c == 'E';
    if (!is_digit(c) && c != '.' && c != '-' && c != '+' && !exponent) break;
    if (exponent && (end + 1 >= text.size() ||
                     (!is_digit(text[end + 1]) && text[end + 1] != '-' && text[end + 1] != '+'))) {
      break;
    }
    ++end;
  }
  return end;
}

double parse_number(std::string_view number) {
  std::string_view digits = number;
  if (!digits.empty() && digits.front() == '+') digits.remove_prefix(1);
  double value = 0;
  const auto [end, ec] = std::from_chars(digits.data(), digits.data() + digits.size(), value);
  if (ec != std::errc{} || end != digits.data() + digits.size() || digits.empty()) {
    throw Error(quoted(number) + " is not a number");
  }
  if (!std::isfinite(value)) throw Error(quoted(number) + " is not a finite number");
  return value;
}

struct DurationUnit {
  std::string_view suffix;
  double nanoseconds;
};
constexpr std::array<DurationUnit, 7> duration_units{
    {{"ns", 1}, {"us", 1e3}, {"\xC2\xB5s", 1e3}, {"ms", 1e6}, {"s", 1e9}, {"min", 60e9}, {"h", 3600e9}}};
constexpr std::string_view duration_unit_list = "ns, us, ms, s, min, h";

// Nanoseconds per `unit` of a duration written `text` with the number `number`.
double duration_scale(std::string_view text, std::string_view number, double amount, std::string_view unit) {
  if (unit.empty()) {
    if (amount != 0) {
      throw Error(quoted(text) + " has no unit (write e.g. " + std::string(number) + "ms or " +
                  std::string(number) + "s; units: " + std::string(duration_unit_list) + ")");
    }
    return 1;
  }
  for (const auto& u : duration_units) {
    if (unit == u.suffix) return u.nanoseconds;
  }
  throw Error(quoted(text) + ": unknown unit " + quoted(unit) +
              " (units: " + std::string(duration_unit_list) + ")");
}

struct SizeUnit {
  std::string_view suffix;
  double bytes;
};
constexpr std::array<SizeUnit, 12> size_units{{{"", 1},
                                               {"B", 1},
                                               {"KiB", 1024.0},
                                               {"MiB", 1024.0 * 1024},
                                               {"GiB", 1024.0 * 1024 * 1024},
                                               {"k", 1e3},
                                               {"kB", 1e3},
                                               {"K", 1024.0},
                                               {"M", 1024.0 * 1024},
                                               {"MB", 1e6},
                                               {"G", 1024.0 * 1024 * 1024},
                                               {"GB", 1e9}}};

}  // namespace

std::chrono::nanoseconds parse_duration(std::string_view text) {
  text = trim(text);
  const std::size_t split = number_end(text);
  const std::string_view number = trim(text.substr(0, split));
  const std::string_view unit = trim(text.substr(split));
  if (number.empty())
    throw Error(quoted(text) + " is not a duration (write a number and a unit: 10ms, 1.5s)");
  const double amount = parse_number(number);
  if (amount < 0) throw Error(quoted(text) + ": a duration cannot be negative");
  const double ns = amount * duration_scale(text, number, amount, unit);
  // The int64 maximum is not a double: it rounds up to 2^63, which must be refused too.
  if (ns >= static_cast<double>(std::numeric_limits<std::int64_t>::max())) {
    throw Error(quoted(text) + " is too long a duration");
  }
  return std::chrono::nanoseconds(static_cast<std::int64_t>(std::llround(ns)));
}

std::size_t parse_size(std::string_view text) {
  const std::string_view value = trim(text);
  double number = 0;
  const auto [end, error] = std::from_chars(value.data(), value.data() + value.size(), number);
  if (error != std::errc{} || !(number >= 0) || !std::isfinite(number)) {
    throw Error("bad size " + quoted(text));
  }
  const std::string_view unit = trim(value.substr(static_cast<std::size_t>(end - value.data())));
  for (const auto& [suffix, factor] : size_units) {
    if (suffix != unit) continue;
    const double bytes = number * factor;
    if (bytes > 1e15) throw Error("size " + quoted(text) + " is too large");
    return static_cast<std::size_t>(std::llround(bytes));
  }
  throw Error("bad size " + quoted(text) + " (units: B, KiB, MiB, GiB, kB, MB, GB)");
}

}  // namespace icom
