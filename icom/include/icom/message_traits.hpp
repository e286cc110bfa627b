#pragma once
/// @file message_traits.hpp
/// @brief What may be sent (the Message concept) and how a message type is identified.
///
/// A topic remembers the name and size of its message type; an endpoint of another type is
/// refused. The default name comes from the compiler; ICOM_MESSAGE gives a stable one, which
/// is recommended when processes built by different compilers share a topic.

#include <string_view>
#include <type_traits>

#include "icom/frame.hpp"
#include "icom/idl/traits.hpp"

namespace icom {

namespace internal {
template <class T>
constexpr std::string_view compiler_type_name() noexcept {
  // "... compiler_type_name() [with T = ns::Type; std::string_view = ...]"
  std::string_view text = __PRETTY_FUNCTION__;
  const auto start = text.find("T = ") + 4;
  const auto end = text.find_first_of(";]", start);
  return text.substr(start, end - start);
}
}  // namespace internal

/// @brief Identity of a message type. Specialise with ICOM_MESSAGE(Type, "name").
template <class T>
struct MessageTraits {
  static constexpr std::string_view name = internal::compiler_type_name<T>();
};

template <>
struct MessageTraits<Frame> {
  static constexpr std::string_view name = "icom::Frame";
};

/// @brief A type icom can carry: Frame, a trivially copyable struct that fits a cache
/// line's alignment (it is placed, not serialised, in the slot), or a type generated from IDL
/// with strings or sequences in it (docs/messages.md: serialised on shm and DDS, handed over
/// as an object on inproc).
template <class T>
concept Message = std::is_same_v<T, Frame> ||
                  (std::is_trivially_copyable_v<T>&& std::is_default_constructible_v<T> &&
                   !std::is_pointer_v<T> && alignof(T) <= 64) ||
                  (idl::Variable<T> && alignof(T) <= 64);

}  // namespace icom

/// @brief Gives a message type a stable name; use at global namespace scope.
#define ICOM_MESSAGE(Type, Name)                    \
  template <>                                       \
  struct icom::MessageTraits<Type> {                \
    static constexpr std::string_view name = Name;  \
  }
