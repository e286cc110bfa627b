#pragma once
/// @file idl/cdr.hpp
/// @brief XCDR1 (plain CDR, little-endian) of generated types, as Cyclone DDS and
/// rmw_cyclonedds write and read it: the encoding icom puts into shm slots and onto DDS.
///
/// The bytes here are the CDR *body*: what follows the 4-byte encapsulation header
/// (`00 01 00 00`), with every value aligned to min(its size, 8) relative to the body's start.
/// Strings: uint32 length including the NUL, the bytes, the NUL. Sequences: uint32 count,
/// then the elements. Arrays: the elements. Enums: uint32. bool: one byte, 0 or 1.
/// Nested structs inline, no padding at their end.
///
/// CONTRACT (issue 16, step 1): these declarations are fixed.

#include <algorithm>
#include <array>
#include <bit>
#include <cstddef>
#include <cstdint>
#include <cstring>
#include <limits>
#include <span>
#include <string>
#include <string_view>
#include <type_traits>
#include <vector>

#include "icom/idl/traits.hpp"

namespace icom::idl {

enum class CdrError : std::uint8_t {
  ok = 0,
  truncated,    ///< fewer bytes than a value, a length or a count claims
  bad_string,   ///< a string length of 0 or without its NUL terminator
  bad_bool,     ///< a boolean other than 0 or 1
  bad_enum,     ///< a value that is not one of the enum's enumerators
  over_bound,   ///< a string or sequence longer than its bound
  too_large,    ///< (writing) the output buffer is smaller than the serialised size
  trailing,     ///< (strict reading only) bytes after the last member beyond padding to 4
  bad_value,    ///< (dynamic writing) a value of the wrong kind, out of range, or an unknown member
};
inline std::string_view to_string(CdrError error) noexcept;

/// What went wrong and where: the byte offset in the body and the member's dotted path
/// (`header.frame_id`, `fields[2].name`; empty when ok).
struct CdrStatus {
  CdrError error = CdrError::ok;
  std::size_t offset = 0;
  std::string path;
  explicit operator bool() const noexcept { return error == CdrError::ok; }
};

/// @brief The exact size of `value`'s CDR body.
template <Struct T>
std::size_t cdr_size(const T& value) noexcept;

/// @brief Whether every string and sequence of `value` is within its bound (what cdr_write
/// checks; inproc, which hands objects over unserialised, checks it too).
template <Struct T>
CdrStatus cdr_check_bounds(const T& value) noexcept;

/// @brief Writes `value`'s body into `out` (at least cdr_size(value) bytes); `written` gets its
/// size. Refuses a string or sequence above its bound (over_bound, naming the member) and a
/// buffer too small (too_large). Padding bytes are zero.
template <Struct T>
CdrStatus cdr_write(const T& value, std::span<std::byte> out, std::size_t& written) noexcept;

/// @brief Reads a body into `out`. Checks every length and count against the bytes left
/// (before allocating: a count never allocates more than the bytes could hold), every bound,
/// bool and enum; ignores bytes after the last member (peers pad, and newer peers may append).
/// On failure `out` is valid but unspecified. Allocation failure (std::bad_alloc) propagates.
template <Struct T>
CdrStatus cdr_read(std::span<const std::byte> in, T& out);

/// @brief Whether `in` is a body cdr_read() would accept, with its verdict (error, offset, path),
/// without decoding it: no object is made, nothing is allocated. What a transport checks on
/// receipt, where the refusal can be logged with the peer, before the reader decodes.
template <Struct T>
CdrStatus cdr_validate(std::span<const std::byte> in) noexcept;

}  // namespace icom::idl

#include "icom/idl/cdr_codec.hpp"
