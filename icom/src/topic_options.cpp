#include "icom/topic_options.hpp"

#include <array>
#include <cctype>
#include <charconv>
#include <cmath>
#include <utility>

#include "icom/error.hpp"

namespace icom {
namespace {

template <class Enum, std::size_t N>
using Names = std::array<std::pair<std::string_view, Enum>, N>;

constexpr Names<Transport, 4> transport_names{{{"inproc", Transport::inproc},
                                               {"shm", Transport::shm},
                                               {"dds", Transport::dds},
                                               {"auto", Transport::automatic}}};
constexpr Names<Pattern, 3> pattern_names{
    {{"pub_sub", Pattern::pub_sub}, {"push_pull", Pattern::push_pull}, {"req_rep", Pattern::req_rep}}};
constexpr Names<Policy, 2> policy_names{{{"keep_latest", Policy::keep_latest}, {"block", Policy::block}}};
constexpr Names<WaitStrategy, 3> wait_names{{{"block", WaitStrategy::block},
                                             {"spin_then_block", WaitStrategy::spin_then_block},
                                             {"busy_poll", WaitStrategy::busy_poll}}};

std::string_view trim(std::string_view text) {
  while (!text.empty() && std::isspace(static_cast<unsigned char>(text.front()))) text.remove_prefix(1);
  while (!text.empty() && std::isspace(static_cast<unsigned char>(text.back()))) text.remove_suffix(1);
  return text;
}

template <class Enum, std::size_t N>
Enum parse_name(std::string_view text, const Names<Enum, N>& names, const char* what) {
  const std::string_view value = trim(text);
  std::string allowed;
  for (const auto& [name, item] : names) {
    if (name == value) return item;
    allowed += (allowed.empty() ? "" : ", ") + std::string(name);
  }
  throw Error("unknown " + std::string(what) + " '" + std::string(text) + "' (allowed: " + allowed + ")");
}

template <class Enum, std::size_t N>
std::string_view name_of(Enum value, const Names<Enum, N>& names) noexcept {
  for (const auto& [name, item] : names) {
    if (item == value) return name;
  }
  return "?";
}

// A non-negative decimal number and the unit after it.
std::pair<double, std::string_view> number_and_unit(std::string_view text, const char* what) {
  const std::string_view value = trim(text);
  double number = 0;
  const auto [end, error] = std::from_chars(value.data(), value.data() + value.size(), number);
  if (error != std::errc{} || !(number >= 0) || !std::isfinite(number)) {
    throw Error("bad " + std::string(what) + " '" + std::string(text) + "'");
  }
  return {number, trim(std::string_view(end, static_cast<std::size_t>(value.data() + value.size() - end)))};
}

std::uint32_t parse_count(std::string_view text, const char* key) {
  const std::string_view value = trim(text);
  std::uint32_t number = 0;
  const auto [end, error] = std::from_chars(value.data(), value.data() + value.size(), number);
  if (error != std::errc{} || end != value.data() + value.size()) {
    throw Error("bad " + std::string(key) + " '" + std::string(text) + "' (a whole number)");
  }
  return number;
}

}  // namespace

Transport parse_transport(std::string_view text) { return parse_name(text, transport_names, "transport"); }
Pattern parse_pattern(std::string_view text) { return parse_name(text, pattern_names, "pattern"); }
Policy parse_policy(std::string_view text) { return parse_name(text, policy_names, "policy"); }
WaitStrategy parse_wait_strategy(std::string_view text) { return parse_name(text, wait_names, "wait strategy"); }

std::string_view to_string(Transport value) noexcept { return name_of(value, transport_names); }
std::string_view to_string(Pattern value) noexcept { return name_of(value, pattern_names); }
std::string_view to_string(Policy value) noexcept { return name_of(value, policy_names); }
std::string_view to_string(WaitStrategy value) noexcept { return name_of(value, wait_names); }

std::size_t parse_size(std::string_view text) {
  const auto [number, unit] = number_and_unit(text, "size");
  constexpr std::array<std::pair<std::string_view, double>, 12> units{{{"", 1},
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
  for (const auto& [name, factor] : units) {
    if (name == unit) {
      const double bytes = number * factor;
      if (bytes > 1e15) throw Error("size '" + std::string(text) + "' is too large");
      return static_cast<std::size_t>(std::llround(bytes));
    }
  }
  throw Error("bad size '" + std::string(text) + "' (units: B, KiB, MiB, GiB, kB, MB, GB)");
}

std::chrono::nanoseconds parse_duration(std::string_view text) {
  const auto [number, unit] = number_and_unit(text, "duration");
  double factor = 0;
  if (unit == "ns") factor = 1;
  else if (unit == "us") factor = 1e3;
  else if (unit == "ms") factor = 1e6;
  else if (unit == "s" || (unit.empty() && number == 0)) factor = 1e9;
  else throw Error("bad duration '" + std::string(text) + "' (units: ns, us, ms, s)");
  const double nanoseconds = number * factor;
  if (nanoseconds > 1e18) throw Error("duration '" + std::string(text) + "' is too long");
  return std::chrono::nanoseconds(static_cast<std::int64_t>(std::llround(nanoseconds)));
}

std::string_view option_keys() noexcept {
  return "transport, depth, policy, max_payload, wait, block_timeout, max_held, max_endpoints";
}

void set_option(TopicOptions& options, std::string_view key, std::string_view value) {
  try {
    if (key == "transport") options.transport = parse_transport(value);
    else if (key == "depth") options.depth = parse_count(value, "depth");
    else if (key == "policy") options.policy = parse_policy(value);
    else if (key == "max_payload") options.max_payload = parse_size(value);
    else if (key == "wait") options.wait = parse_wait_strategy(value);
    else if (key == "block_timeout") options.block_timeout = parse_duration(value);
    else if (key == "max_held") options.max_held = parse_count(value, "max_held");
    else if (key == "max_endpoints") options.max_endpoints = parse_count(value, "max_endpoints");
    else throw Error("unknown key (allowed: " + std::string(option_keys()) + ")");
  } catch (const Error& error) {
    throw Error("topic '" + options.name + "', key '" + std::string(key) + "': " + error.what());
  }
}

void TopicOptions::validate() const {
  auto fail = [&](const std::string& why) { throw Error("topic '" + name + "': " + why); };
  if (name.empty()) throw Error("a topic needs a name");
  if (name.size() > 200) fail("the name is longer than 200 characters");
  for (const char c : name) {
    if (static_cast<unsigned char>(c) < 0x20 || c == 0x7f) fail("the name contains a control character");
  }
  if (depth < 1 || depth > 1024) fail("depth " + std::to_string(depth) + " is outside 1 ... 1024");
  if (max_held < 1 || max_held > 1024) fail("max_held " + std::to_string(max_held) + " is outside 1 ... 1024");
  if (max_endpoints < 2 || max_endpoints > 1024) fail("max_endpoints " + std::to_string(max_endpoints) + " is outside 2 ... 1024");
  if (max_payload > (std::size_t{1} << 35)) fail("max_payload above 32 GiB");
  if (block_timeout < std::chrono::nanoseconds::zero()) fail("block_timeout is negative");
}

}  // namespace icom
