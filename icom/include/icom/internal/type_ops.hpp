#pragma once
/// @file internal/type_ops.hpp
/// @brief Internal: a generated type as the transports see it, without its C++ type: how to
/// size, write, check and read its CDR, and how to destroy an object of it left in a slot.
///
/// What a slot of a lane holds (TopicSpec::ops[lane]):
///  - no ops (a trivially copyable struct or a Frame): the bytes, as always;
///  - ops->fixed (a generated type without strings or sequences: trivially copyable): the
///    object's bytes, like any struct; a wire that needs CDR (ros2) converts with the ops;
///  - otherwise: on shm and DDS the CDR body (idl/cdr.hpp; slot size = body size), on inproc
///    a live object of the type, constructed in the slot by its loan and destroyed by the
///    transport when the slot is loaned again or the topic goes.

#include <cstddef>
#include <memory>
#include <new>
#include <span>
#include <string>
#include <type_traits>

#include "icom/idl/message.hpp"
#include "icom/internal/topic_transport.hpp"

namespace icom::internal {

struct TypeOps {
  std::shared_ptr<const idl::TypeInfo> (*describe)();
  bool fixed;                // trivially copyable: the object's bytes are placed in slots
  std::size_t object_size;   // sizeof(T)
  std::size_t object_align;  // alignof(T)
  std::size_t (*cdr_size)(const void* object) noexcept;
  idl::CdrStatus (*cdr_write)(const void* object, std::span<std::byte> out, std::size_t& written) noexcept;
  // Reads `in` into the object at `object` (an existing T). Throws std::bad_alloc only.
  idl::CdrStatus (*cdr_read)(std::span<const std::byte> in, void* object);
  // Whether `in` is a valid body (idl::cdr_validate: no object, no allocation).
  idl::CdrStatus (*cdr_check)(std::span<const std::byte> in) noexcept;
  void (*destroy)(void* object) noexcept;
};

/// A type hash as 16 hex digits (a topic's identity carries it).
inline std::string hex_hash(std::uint64_t hash) {
  static constexpr char digits[] = "0123456789abcdef";
  std::string text(16, '0');
  for (int i = 15; i >= 0; --i, hash >>= 4) text[static_cast<std::size_t>(i)] = digits[hash & 15];
  return text;
}

/// The largest message of each lane of `spec` carrying a generated type with strings or
/// sequences, on `transport` (resolved): an object on inproc, at most max_payload CDR bytes
/// elsewhere. Lanes of other types keep their size.
inline void size_variable_lanes(TopicSpec& spec, Transport transport, std::size_t max_payload) noexcept {
  for (int lane = 0; lane < 2; ++lane) {
    const TypeOps* ops = spec.ops[lane];
    if (ops == nullptr || ops->fixed) continue;
    spec.message_size[lane] = transport == Transport::inproc ? ops->object_size : max_payload;
  }
}

template <idl::Struct T>
const TypeOps& type_ops() noexcept {
  static const TypeOps ops{
      [] { return idl::describe<T>(); },
      std::is_trivially_copyable_v<T>,
      sizeof(T),
      alignof(T),
      [](const void* object) noexcept { return idl::cdr_size(*static_cast<const T*>(object)); },
      [](const void* object, std::span<std::byte> out, std::size_t& written) noexcept {
        return idl::cdr_write(*static_cast<const T*>(object), out, written);
      },
      [](std::span<const std::byte> in, void* object) { return idl::cdr_read(in, *static_cast<T*>(object)); },
      [](std::span<const std::byte> in) noexcept { return idl::cdr_validate<T>(in); },
      [](void* object) noexcept { static_cast<T*>(object)->~T(); },
  };
  return ops;
}

}  // namespace icom::internal
