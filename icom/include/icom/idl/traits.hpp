#pragma once
/// @file idl/traits.hpp
/// @brief What the generator (`icom_add_messages`, docs/messages.md) writes for each IDL type,
/// and what the rest of icom reads of it: the protocol between generated code and icom.
///
/// For an IDL struct `module geometry_msgs { module msg { struct PoseStamped {...}; }; };` the
/// generated header `geometry_msgs/msg/PoseStamped.hpp` holds
/// @code
///   namespace geometry_msgs::msg {
///   struct PoseStamped {
///     ::std_msgs::msg::Header header{};
///     ::geometry_msgs::msg::Pose pose{};
///     friend bool operator==(const PoseStamped&, const PoseStamped&) = default;
///   };
///   }  // namespace geometry_msgs::msg
///   template <>
///   struct icom::idl::Traits<::geometry_msgs::msg::PoseStamped> {
///     static constexpr std::string_view name = "geometry_msgs::msg::PoseStamped";
///     static constexpr std::string_view ros2_name = "geometry_msgs::msg::dds_::PoseStamped_";
///     template <class Visitor, class Self>
///     static constexpr void fields(Visitor&& visit, Self& self) {
///       visit(::icom::idl::Field{"header"}, self.header);
///       visit(::icom::idl::Field{"pose"}, self.pose);
///     }
///   };
///   ICOM_IDL_REGISTER(::geometry_msgs::msg::PoseStamped, geometry_msgs__msg__PoseStamped)
/// @endcode
/// C++ types of the members: boolean bool, char char, octet and uint8 std::uint8_t, int8
/// std::int8_t, (u)int16/short std::(u)int16_t, (u)int32/long std::(u)int32_t, (u)int64/long
/// long std::(u)int64_t, float, double; string and string<N> std::string; sequence<T> and
/// sequence<T, N> std::vector<T>; `T x[N][M]` std::array<std::array<T, M>, N>; structs and
/// enums by their C++ name; typedefs resolved. Collections nest once: an array or a sequence
/// of a primitive, a string, an enum or a struct (what ROS 2 messages can say); the generator
/// refuses the rest (unions, sequences of sequences, wstring, long double, @optional,
/// inheritance) with an error naming the file and line.

#include <array>
#include <cstdint>
#include <string>
#include <string_view>
#include <type_traits>
#include <vector>

namespace icom::idl {

/// @brief One member, as `fields()` names it to a visitor.
struct Field {
  std::string_view name;
  /// sequence<T, N>: N; 0 for unbounded sequences and for anything that is not a sequence.
  std::uint32_t sequence_bound = 0;
  /// string<N>: N, for a string member or the strings of an array or sequence; 0 unbounded.
  std::uint32_t string_bound = 0;
};

/// @brief Specialised by generated code for every IDL struct (see the file comment):
/// `name` (the IDL scoped name), `ros2_name` (`pkg::msg::dds_::Name_` for a struct in a module
/// `pkg::msg` or `pkg::srv`, else empty) and `fields(visitor, self)`, which calls
/// `visitor(Field, member)` once per member in declaration order (Self is T or const T).
template <class T>
struct Traits;

/// @brief One enumerator of an IDL enum.
struct Enumerator {
  std::string_view name;
  std::uint32_t value;
};

/// @brief Specialised by generated code for every IDL enum (an `enum class E : std::uint32_t`):
/// `name` (IDL scoped name) and `values` (a std::array<Enumerator, N> in declaration order).
template <class E>
struct EnumTraits;

/// @brief A generated struct type.
template <class T>
concept Struct = requires {
  { Traits<T>::name } -> std::convertible_to<std::string_view>;
  { Traits<T>::ros2_name } -> std::convertible_to<std::string_view>;
};

/// @brief A generated enum type.
template <class E>
concept Enum = std::is_enum_v<E> && requires {
  { EnumTraits<E>::name } -> std::convertible_to<std::string_view>;
  EnumTraits<E>::values;
};

/// @brief A generated struct with a string or a sequence somewhere in it: icom serialises it
/// (CDR) on shm and DDS and hands the object itself over on inproc. A generated struct without
/// one is trivially copyable and travels like any trivially copyable struct (placed in the
/// slot, zero copy) except where the wire needs CDR (`ros2 = true`).
template <class T>
concept Variable = Struct<T> && !std::is_trivially_copyable_v<T>;

/// @brief Registers a generated type with icom's type registry (icom/idl/registry.hpp), which
/// `compage topic` reads; generated headers do it for every struct they define.
template <class T>
bool register_type() noexcept;

}  // namespace icom::idl

/// @brief Registers a generated struct when the program or plugin that includes its header
/// loads (one inline variable per type: once however many translation units include it).
/// `Id` is the scoped name with `::` as `__` (geometry_msgs__msg__PoseStamped).
#define ICOM_IDL_REGISTER(Type, Id)      \
  namespace icom::idl::registration {    \
  inline const bool Id = ::icom::idl::register_type<Type>(); \
  }
