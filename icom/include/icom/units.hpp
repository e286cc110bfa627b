#pragma once
/// @file units.hpp
/// @brief The one grammar of durations and sizes in configuration values: icom's topic and
/// DDS keys and compage's duration parameters all parse with these.

#include <chrono>
#include <cstddef>
#include <string_view>

namespace icom {

/// @brief A non-negative number and a unit: `ns`, `us` (or `µs`), `ms`, `s`, `min`, `h`
/// ("250ms", "1.5 s", "2min", "1e3us"); `0` needs no unit.
/// @throws icom::Error naming the text: no number, no unit, an unknown unit, negative, too long.
std::chrono::nanoseconds parse_duration(std::string_view text);

/// @brief Bytes: a non-negative number, optionally with a unit: `B`, `KiB`/`K`, `MiB`/`M`,
/// `GiB`/`G` (powers of 1024), `k`/`kB`, `MB`, `GB` (powers of 1000) ("4096", "64KiB",
/// "1.5 MB"). @throws icom::Error naming the text and the units.
std::size_t parse_size(std::string_view text);

}  // namespace icom
