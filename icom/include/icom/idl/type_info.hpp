#pragma once
/// @file idl/type_info.hpp
/// @brief A generated type described at run time: its members, their kinds, shapes and bounds.
/// What tools that do not know the C++ type read (`compage topic echo/pub`, the type hash, the
/// dynamic CDR codec), built once per type from Traits<T>::fields by a describing visitor.
///
/// CONTRACT (issue 16, step 1): the declarations below are fixed; the implementation of
/// describe<T>() and of the hash lives with them.

#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "icom/idl/traits.hpp"

namespace icom::idl {

enum class Kind : std::uint8_t {
  boolean, char8, octet_or_uint8, int8, int16, uint16, int32, uint32, int64, uint64, float32, float64,
  string, enumeration, structure,
};

enum class Shape : std::uint8_t {
  single,    ///< one value
  array,     ///< `length` values, no count on the wire (multi-dimensional arrays flattened)
  sequence,  ///< a count, then that many values; `length` is the bound (0: unbounded)
};

struct EnumInfo {
  std::string name;  ///< IDL scoped name
  std::vector<std::pair<std::string, std::uint32_t>> values;
};

struct TypeInfo;

struct MemberInfo {
  std::string name;
  Kind kind = Kind::int32;
  Shape shape = Shape::single;
  std::uint32_t length = 0;                 ///< array: elements; sequence: bound (0: none)
  std::vector<std::uint32_t> dimensions;    ///< array: each dimension, outermost first
  std::uint32_t string_bound = 0;           ///< Kind::string: string<N>; 0: unbounded
  std::shared_ptr<const TypeInfo> type;     ///< Kind::structure
  std::shared_ptr<const EnumInfo> enumeration;  ///< Kind::enumeration
};

struct TypeInfo {
  std::string name;       ///< IDL scoped name, `geometry_msgs::msg::PoseStamped`
  std::string ros2_name;  ///< `geometry_msgs::msg::dds_::PoseStamped_`, or empty
  std::vector<MemberInfo> members;
  bool fixed_size = false;  ///< no string or sequence anywhere (the C++ type is trivially copyable)
  /// FNV-1a 64 of canonical(): two builds agree exactly when their definitions do.
  std::uint64_t hash = 0;
  /// The definition as one line, every nested type spelled out: names, kinds, shapes, bounds.
  std::string canonical() const;
};

/// @brief The description of generated struct T (built on first use, then shared).
template <Struct T>
std::shared_ptr<const TypeInfo> describe();

}  // namespace icom::idl

#include "icom/idl/type_info_impl.hpp"  // IWYU pragma: export
