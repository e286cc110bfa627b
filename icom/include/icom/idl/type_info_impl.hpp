#pragma once
/// @file idl/type_info_impl.hpp
/// @brief Implementation of describe<T>() (included by idl/type_info.hpp; not included on its
/// own): a describing visitor over Traits<T>::fields that looks only at each member's C++ type.

#include <array>
#include <cstddef>
#include <cstdint>
#include <memory>
#include <string>
#include <type_traits>
#include <vector>

#include "icom/idl/type_info.hpp"

namespace icom::idl {
namespace detail {

/// @brief Sets `fixed_size` and `hash` of a description whose members are complete.
void finish_description(TypeInfo& type);

template <class T>
struct IsStdArray : std::false_type {};
template <class T, std::size_t N>
struct IsStdArray<std::array<T, N>> : std::true_type {};
template <class T>
struct IsStdVector : std::false_type {};
template <class T, class A>
struct IsStdVector<std::vector<T, A>> : std::true_type {};

template <class T>
inline constexpr bool dependent_false = false;

template <Enum E>
std::shared_ptr<const EnumInfo> describe_enum() {
  // A function-local static: built once, thread-safe (C++11 magic statics).
  static const std::shared_ptr<const EnumInfo> info = [] {
    auto made = std::make_shared<EnumInfo>();
    made->name = std::string(EnumTraits<E>::name);
    for (const Enumerator& enumerator : EnumTraits<E>::values)
      made->values.emplace_back(std::string(enumerator.name), enumerator.value);
    return std::shared_ptr<const EnumInfo>(std::move(made));
  }();
  return info;
}

/// The element kind of a member (after arrays and a sequence are taken off).
template <class E>
void describe_element(MemberInfo& member) {
  if constexpr (std::is_same_v<E, bool>) {
    member.kind = Kind::boolean;
  } else if constexpr (std::is_same_v<E, char>) {
    member.kind = Kind::char8;
  } else if constexpr (std::is_same_v<E, std::uint8_t>) {
    member.kind = Kind::octet_or_uint8;
  } else if constexpr (std::is_same_v<E, std::int8_t>) {
    member.kind = Kind::int8;
  } else if constexpr (std::is_same_v<E, std::int16_t>) {
    member.kind = Kind::int16;
  } else if constexpr (std::is_same_v<E, std::uint16_t>) {
    member.kind = Kind::uint16;
  } else if constexpr (std::is_same_v<E, std::int32_t>) {
    member.kind = Kind::int32;
  } else if constexpr (std::is_same_v<E, std::uint32_t>) {
    member.kind = Kind::uint32;
  } else if constexpr (std::is_same_v<E, std::int64_t>) {
    member.kind = Kind::int64;
  } else if constexpr (std::is_same_v<E, std::uint64_t>) {
    member.kind = Kind::uint64;
  } else if constexpr (std::is_same_v<E, float>) {
    member.kind = Kind::float32;
  } else if constexpr (std::is_same_v<E, double>) {
    member.kind = Kind::float64;
  } else if constexpr (std::is_same_v<E, std::string>) {
    member.kind = Kind::string;
  } else if constexpr (Enum<E>) {
    member.kind = Kind::enumeration;
    member.enumeration = describe_enum<E>();
  } else if constexpr (Struct<E>) {
    member.kind = Kind::structure;
    member.type = describe<E>();
  } else {
    static_assert(dependent_false<E>, "icom::idl: a member type that IDL types cannot have");
  }
}

/// std::array nesting is flattened: `dimensions` outermost first, `length` their product.
template <class A>
void describe_array(MemberInfo& member) {
  using Element = typename A::value_type;
  member.dimensions.push_back(static_cast<std::uint32_t>(std::tuple_size_v<A>));
  if constexpr (IsStdArray<Element>::value) {
    describe_array<Element>(member);
  } else {
    static_assert(!IsStdVector<Element>::value, "icom::idl: an array of sequences");
    describe_element<Element>(member);
  }
}

template <class M>
MemberInfo describe_member(const Field& field) {
  MemberInfo member;
  member.name = std::string(field.name);
  member.string_bound = field.string_bound;
  if constexpr (IsStdArray<M>::value) {
    member.shape = Shape::array;
    describe_array<M>(member);
    std::uint64_t length = 1;
    for (std::uint32_t dimension : member.dimensions) length *= dimension;
    member.length = static_cast<std::uint32_t>(length);
  } else if constexpr (IsStdVector<M>::value) {
    using Element = typename M::value_type;
    static_assert(!IsStdVector<Element>::value && !IsStdArray<Element>::value,
                  "icom::idl: a sequence of sequences or arrays");
    member.shape = Shape::sequence;
    member.length = field.sequence_bound;
    describe_element<Element>(member);
  } else {
    describe_element<M>(member);
  }
  if (member.kind != Kind::string) member.string_bound = 0;
  return member;
}

struct DescribingVisitor {
  TypeInfo& type;
  template <class M>
  void operator()(const Field& field, const M& /*member*/) const {
    type.members.push_back(describe_member<std::remove_cv_t<M>>(field));
  }
};

template <Struct T>
std::shared_ptr<const TypeInfo> build_description() {
  auto made = std::make_shared<TypeInfo>();
  made->name = std::string(Traits<T>::name);
  made->ros2_name = std::string(Traits<T>::ros2_name);
  // fields() needs an object; only the members' types are looked at.
  const T scratch{};
  Traits<T>::fields(DescribingVisitor{*made}, scratch);
  finish_description(*made);
  return made;
}

}  // namespace detail

template <Struct T>
std::shared_ptr<const TypeInfo> describe() {
  static const std::shared_ptr<const TypeInfo> info = detail::build_description<T>();
  return info;
}

}  // namespace icom::idl
