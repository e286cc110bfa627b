#pragma once
/// @file idl/dynamic.hpp
/// @brief CDR of a described type (TypeInfo) without its C++ type: what `compage topic echo`
/// decodes and `compage topic pub` / `compage call` encode. The bytes are exactly those of
/// idl/cdr.hpp for the same type (the tests check both ways).
///
/// CONTRACT (issue 16, step 1): these declarations are fixed.

#include <cstddef>
#include <cstdint>
#include <span>
#include <string>
#include <utility>
#include <variant>
#include <vector>

#include "icom/idl/cdr.hpp"
#include "icom/idl/type_info.hpp"

namespace icom::idl {

/// @brief A value of a described type: a struct is its members in order (name, value), an
/// array or sequence a list; bool, signed integers (int64), unsigned integers and octets
/// (uint64), floating point (double), strings and chars (string; a char is one character),
/// enums (string: the enumerator's name).
struct Value {
  using List = std::vector<Value>;
  using Members = std::vector<std::pair<std::string, Value>>;
  std::variant<std::monostate, bool, std::int64_t, std::uint64_t, double, std::string, List, Members> data;
};

/// @brief Reads a body of `type` into `out` with the checks of cdr_read().
CdrStatus dynamic_read(const TypeInfo& type, std::span<const std::byte> in, Value& out);

/// @brief Writes `in` as a body of `type` into `out` (replacing its contents). A member that
/// `in` leaves out takes its zero value (0, false, "", empty, the first enumerator); a member
/// `in` names that the type lacks, a value of the wrong kind or out of its type's range (300
/// for an octet, -1 for a uint32, 2.5 for an integer, an unknown enumerator), an array of the
/// wrong length, a string or sequence above its bound: bad_value or over_bound, with the
/// member's path. Integers are accepted for floating-point members, int64 and uint64 for each
/// other within range.
CdrStatus dynamic_write(const TypeInfo& type, const Value& in, std::vector<std::byte>& out);

}  // namespace icom::idl
