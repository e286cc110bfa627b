#pragma once
/// @file idl/cdr_codec.hpp
/// @brief The templates behind idl/cdr.hpp (included by it): one walk over Traits<T>::fields
/// per direction. Internal; use the functions of cdr.hpp.

#include "icom/idl/cdr.hpp"

namespace icom::idl::cdr {

static_assert(std::endian::native == std::endian::little,
              "icom's CDR codec copies little-endian values as they are in memory");

template <class T>
struct is_vector : std::false_type {};
template <class T, class A>
struct is_vector<std::vector<T, A>> : std::true_type {};
template <class T>
struct is_std_array : std::false_type {};
template <class T, std::size_t N>
struct is_std_array<std::array<T, N>> : std::true_type {};

/// A value copied as its bytes: integers, floating point, char (not bool, not enums: checked).
template <class T>
inline constexpr bool is_plain_v = std::is_arithmetic_v<T> && !std::is_same_v<T, bool>;

/// The alignment (and size) of a primitive on the wire.
template <class T>
constexpr std::size_t wire_align() noexcept {
  if constexpr (std::is_enum_v<T>)
    return 4;
  else
    return std::min<std::size_t>(sizeof(T), 8);
}

constexpr std::size_t align_up(std::size_t pos, std::size_t align) noexcept {
  return (pos + align - 1) & ~(align - 1);
}

/// Prefixes a member's name (or an index) to the path of an error found inside it.
inline void prefix_path(std::string& path, std::string_view segment) {
  if (path.empty() || path.front() == '[')
    path.insert(0, segment);
  else
    path.insert(0, std::string(segment) + ".");
}
inline std::string index_segment(std::size_t i) {
  return "[" + std::to_string(i) + "]";
}

// ---- writing (and sizing: Writer with out == nullptr counts only) ----

struct Writer {
  std::byte* out = nullptr;  // null: only count
  std::size_t capacity = 0;
  std::size_t pos = 0;
  CdrStatus status{};

  bool fail(CdrError error) {
    status.error = error;
    status.offset = pos;
    return false;
  }
  bool put(const void* bytes, std::size_t size, std::size_t align) {
    const std::size_t start = align_up(pos, align);
    if (out != nullptr) {
      if (start + size > capacity || start + size < start) return fail(CdrError::too_large);
      std::memset(out + pos, 0, start - pos);
      if (size != 0) std::memcpy(out + start, bytes, size);
    }
    pos = start + size;
    return true;
  }
  bool put_u32(std::uint32_t value) { return put(&value, 4, 4); }
};

template <class T>
bool write_value(Writer& w, const T& value, const Field& field);

template <class T>
bool write_elements(Writer& w, const T* values, std::size_t count, const Field& field) {
  if constexpr (is_plain_v<T>) {
    if (count == 0) return true;
    return w.put(values, sizeof(T) * count, wire_align<T>());
  } else {
    for (std::size_t i = 0; i < count; ++i) {
      if (!write_value(w, values[i], field)) {
        prefix_path(w.status.path, index_segment(i));
        return false;
      }
    }
    return true;
  }
}

template <class T>
bool write_value(Writer& w, const T& value, const Field& field) {
  if constexpr (std::is_same_v<T, bool>) {
    const std::uint8_t byte = value ? 1 : 0;
    return w.put(&byte, 1, 1);
  } else if constexpr (std::is_enum_v<T>) {
    const auto raw = static_cast<std::uint32_t>(value);
    return w.put_u32(raw);
  } else if constexpr (is_plain_v<T>) {
    return w.put(&value, sizeof(T), wire_align<T>());
  } else if constexpr (std::is_same_v<T, std::string>) {
    if (field.string_bound != 0 && value.size() > field.string_bound) return w.fail(CdrError::over_bound);
    if (value.size() >= std::numeric_limits<std::uint32_t>::max()) return w.fail(CdrError::too_large);
    if (!w.put_u32(static_cast<std::uint32_t>(value.size() + 1))) return false;
    const char nul = '\0';
    return w.put(value.data(), value.size(), 1) && w.put(&nul, 1, 1);
  } else if constexpr (is_std_array<T>::value) {
    return write_elements(w, value.data(), value.size(), field);
  } else if constexpr (is_vector<T>::value) {
    if (field.sequence_bound != 0 && value.size() > field.sequence_bound) return w.fail(CdrError::over_bound);
    if (value.size() > std::numeric_limits<std::uint32_t>::max()) return w.fail(CdrError::too_large);
    if (!w.put_u32(static_cast<std::uint32_t>(value.size()))) return false;
    if constexpr (std::is_same_v<typename T::value_type, bool>) {
      for (std::size_t i = 0; i < value.size(); ++i) {
        const std::uint8_t byte = value[i] ? 1 : 0;
        if (!w.put(&byte, 1, 1)) return false;
      }
      return true;
    } else {
      return write_elements(w, value.data(), value.size(), field);
    }
  } else {
    static_assert(Struct<T>, "not a type of idl/traits.hpp's mapping");
    bool ok = true;
    Traits<T>::fields(
        [&](const Field& member, const auto& member_value) {
          if (!ok) return;
          if (!write_value(w, member_value, member)) {
            prefix_path(w.status.path, member.name);
            ok = false;
          }
        },
        value);
    return ok;
  }
}

// ---- reading ----

struct Reader {
  const std::byte* in = nullptr;
  std::size_t size = 0;
  std::size_t pos = 0;
  CdrStatus status{};

  bool fail(CdrError error, std::size_t at) {
    status.error = error;
    status.offset = at;
    return false;
  }
  // Aligns, then makes sure `bytes` follow; returns where they start.
  bool need(std::size_t bytes, std::size_t align, std::size_t& start) {
    start = align_up(pos, align);
    if (start > size || size - start < bytes) return fail(CdrError::truncated, pos);
    return true;
  }
  bool get(void* out, std::size_t bytes, std::size_t align) {
    std::size_t start = 0;
    if (!need(bytes, align, start)) return false;
    if (bytes != 0) std::memcpy(out, in + start, bytes);
    pos = start + bytes;
    return true;
  }
  bool get_u32(std::uint32_t& value) { return get(&value, 4, 4); }
  std::size_t left() const noexcept { return pos < size ? size - pos : 0; }
};

// The fewest bytes one value of T can take on the wire (a sequence's count is checked
// against it before anything is allocated). Never 0.
template <class T>
std::size_t min_wire_size();

template <class T>
std::size_t min_wire_size_uncached() {
  if constexpr (std::is_same_v<T, bool> || std::is_enum_v<T> || is_plain_v<T>) {
    return std::is_enum_v<T> ? 4 : sizeof(T);
  } else if constexpr (std::is_same_v<T, std::string>) {
    return 5;  // length and the NUL
  } else if constexpr (is_std_array<T>::value) {
    return std::tuple_size_v<T> * min_wire_size<typename T::value_type>();
  } else if constexpr (is_vector<T>::value) {
    return 4;
  } else {
    std::size_t total = 0;
    const T probe{};
    Traits<T>::fields(
        [&](const Field&, const auto& member) {
          total += min_wire_size<std::remove_cvref_t<decltype(member)>>();
        },
        probe);
    return total;
  }
}

template <class T>
std::size_t min_wire_size() {
  static const std::size_t size = std::max<std::size_t>(1, min_wire_size_uncached<T>());
  return size;
}

template <class T>
bool read_value(Reader& r, T& value, const Field& field);

template <class E>
bool is_enumerator(std::uint32_t raw) noexcept {
  for (const auto& e : EnumTraits<E>::values)
    if (e.value == raw) return true;
  return false;
}

template <class T>
bool read_elements(Reader& r, T* values, std::size_t count, const Field& field) {
  if constexpr (is_plain_v<T>) {
    if (count == 0) return true;
    return r.get(values, sizeof(T) * count, wire_align<T>());
  } else {
    for (std::size_t i = 0; i < count; ++i) {
      if (!read_value(r, values[i], field)) {
        prefix_path(r.status.path, index_segment(i));
        return false;
      }
    }
    return true;
  }
}

inline bool read_bool(Reader& r, bool& value) {
  std::uint8_t byte = 0;
  const std::size_t at = r.pos;
  if (!r.get(&byte, 1, 1)) return false;
  if (byte > 1) return r.fail(CdrError::bad_bool, at);
  value = byte != 0;
  return true;
}

template <class T>
bool read_value(Reader& r, T& value, const Field& field) {
  if constexpr (std::is_same_v<T, bool>) {
    return read_bool(r, value);
  } else if constexpr (std::is_enum_v<T>) {
    std::uint32_t raw = 0;
    const std::size_t at = align_up(r.pos, 4);
    if (!r.get_u32(raw)) return false;
    if (!is_enumerator<T>(raw)) return r.fail(CdrError::bad_enum, at);
    value = static_cast<T>(raw);
    return true;
  } else if constexpr (is_plain_v<T>) {
    return r.get(&value, sizeof(T), wire_align<T>());
  } else if constexpr (std::is_same_v<T, std::string>) {
    std::uint32_t length = 0;
    const std::size_t at = align_up(r.pos, 4);
    if (!r.get_u32(length)) return false;
    if (length == 0) return r.fail(CdrError::bad_string, at);
    if (length > r.left()) return r.fail(CdrError::truncated, at);
    if (field.string_bound != 0 && length - 1 > field.string_bound) return r.fail(CdrError::over_bound, at);
    const char* text = reinterpret_cast<const char*>(r.in + r.pos);
    if (text[length - 1] != '\0') return r.fail(CdrError::bad_string, at);
    value.assign(text, length - 1);
    r.pos += length;
    return true;
  } else if constexpr (is_std_array<T>::value) {
    return read_elements(r, value.data(), value.size(), field);
  } else if constexpr (is_vector<T>::value) {
    using Element = typename T::value_type;
    std::uint32_t count = 0;
    const std::size_t at = align_up(r.pos, 4);
    if (!r.get_u32(count)) return false;
    if (field.sequence_bound != 0 && count > field.sequence_bound) return r.fail(CdrError::over_bound, at);
    // Before any allocation: could the bytes left hold `count` elements at all?
    if (count > r.left() / min_wire_size<Element>()) return r.fail(CdrError::truncated, at);
    if constexpr (std::is_same_v<Element, bool>) {
      value.assign(count, false);
      for (std::uint32_t i = 0; i < count; ++i) {
        bool element = false;
        if (!read_bool(r, element)) {
          prefix_path(r.status.path, index_segment(i));
          return false;
        }
        value[i] = element;
      }
      return true;
    } else {
      value.resize(count);
      return read_elements(r, value.data(), value.size(), field);
    }
  } else {
    static_assert(Struct<T>, "not a type of idl/traits.hpp's mapping");
    bool ok = true;
    Traits<T>::fields(
        [&](const Field& member, auto& member_value) {
          if (!ok) return;
          if (!read_value(r, member_value, member)) {
            prefix_path(r.status.path, member.name);
            ok = false;
          }
        },
        value);
    return ok;
  }
}

// ---- checking without decoding (no object, no allocation): read_value's verdicts ----

template <class T>
const T& probe() {  // a value to bind Traits<T>::fields to when only the member types matter
  static const T value{};
  return value;
}

template <class T>
bool check_value(Reader& r, const Field& field);

template <class T>
bool check_elements(Reader& r, std::size_t count, const Field& field) {
  if constexpr (is_plain_v<T>) {
    if (count == 0) return true;
    std::size_t start = 0;
    if (!r.need(sizeof(T) * count, wire_align<T>(), start)) return false;
    r.pos = start + sizeof(T) * count;
    return true;
  } else {
    for (std::size_t i = 0; i < count; ++i) {
      if (!check_value<T>(r, field)) {
        prefix_path(r.status.path, index_segment(i));
        return false;
      }
    }
    return true;
  }
}

template <class T>
bool check_value(Reader& r, const Field& field) {
  if constexpr (std::is_same_v<T, bool>) {
    bool value = false;
    return read_bool(r, value);
  } else if constexpr (std::is_enum_v<T>) {
    T value{};
    return read_value(r, value, field);
  } else if constexpr (is_plain_v<T>) {
    return check_elements<T>(r, 1, field);
  } else if constexpr (std::is_same_v<T, std::string>) {
    std::uint32_t length = 0;
    const std::size_t at = align_up(r.pos, 4);
    if (!r.get_u32(length)) return false;
    if (length == 0) return r.fail(CdrError::bad_string, at);
    if (length > r.left()) return r.fail(CdrError::truncated, at);
    if (field.string_bound != 0 && length - 1 > field.string_bound) return r.fail(CdrError::over_bound, at);
    if (r.in[r.pos + length - 1] != std::byte{0}) return r.fail(CdrError::bad_string, at);
    r.pos += length;
    return true;
  } else if constexpr (is_std_array<T>::value) {
    return check_elements<typename T::value_type>(r, std::tuple_size_v<T>, field);
  } else if constexpr (is_vector<T>::value) {
    using Element = typename T::value_type;
    std::uint32_t count = 0;
    const std::size_t at = align_up(r.pos, 4);
    if (!r.get_u32(count)) return false;
    if (field.sequence_bound != 0 && count > field.sequence_bound) return r.fail(CdrError::over_bound, at);
    if (count > r.left() / min_wire_size<Element>()) return r.fail(CdrError::truncated, at);
    if constexpr (std::is_same_v<Element, bool>) {
      for (std::uint32_t i = 0; i < count; ++i) {
        bool element = false;
        if (!read_bool(r, element)) {
          prefix_path(r.status.path, index_segment(i));
          return false;
        }
      }
      return true;
    } else {
      return check_elements<Element>(r, count, field);
    }
  } else {
    static_assert(Struct<T>, "not a type of idl/traits.hpp's mapping");
    bool ok = true;
    Traits<T>::fields(
        [&](const Field& member, const auto& member_value) {
          if (!ok) return;
          if (!check_value<std::remove_cvref_t<decltype(member_value)>>(r, member)) {
            prefix_path(r.status.path, member.name);
            ok = false;
          }
        },
        probe<T>());
    return ok;
  }
}

}  // namespace icom::idl::cdr

namespace icom::idl {

inline std::string_view to_string(CdrError error) noexcept {
  switch (error) {
    case CdrError::ok: return "ok";
    case CdrError::truncated: return "truncated (a length or count past the end)";
    case CdrError::bad_string: return "a string without its terminator (or of length 0)";
    case CdrError::bad_bool: return "a boolean other than 0 or 1";
    case CdrError::bad_enum: return "not an enumerator of its enum";
    case CdrError::over_bound: return "a string or sequence above its bound";
    case CdrError::too_large: return "larger than the room for it";
    case CdrError::trailing: return "bytes after the last member";
    case CdrError::bad_value: return "a value of the wrong kind or out of range";
  }
  return "unknown CDR error";
}

template <Struct T>
std::size_t cdr_size(const T& value) noexcept {
  cdr::Writer counter;
  try {
    cdr::write_value(counter, value, Field{});
  } catch (...) {  // only the error path's string can throw
  }
  return counter.pos;
}

template <Struct T>
CdrStatus cdr_check_bounds(const T& value) noexcept {
  cdr::Writer counter;  // counts only, and checks every bound on the way
  try {
    if (!cdr::write_value(counter, value, Field{})) return std::move(counter.status);
  } catch (...) {
    return CdrStatus{CdrError::too_large, counter.pos, {}};
  }
  return {};
}

template <Struct T>
CdrStatus cdr_write(const T& value, std::span<std::byte> out, std::size_t& written) noexcept {
  cdr::Writer writer;
  writer.out = out.data();
  writer.capacity = out.size();
  written = 0;
  try {
    if (!cdr::write_value(writer, value, Field{})) return std::move(writer.status);
  } catch (...) {
    return CdrStatus{CdrError::too_large, writer.pos, {}};
  }
  written = writer.pos;
  return {};
}

template <Struct T>
CdrStatus cdr_validate(std::span<const std::byte> in) noexcept {
  cdr::Reader reader;
  reader.in = in.data();
  reader.size = in.size();
  try {
    if (!cdr::check_value<T>(reader, Field{})) return std::move(reader.status);
  } catch (...) {  // only the error path's string can throw
    return CdrStatus{reader.status.error, reader.status.offset, {}};
  }
  return {};
}

template <Struct T>
CdrStatus cdr_read(std::span<const std::byte> in, T& out) {
  cdr::Reader reader;
  reader.in = in.data();
  reader.size = in.size();
  if (!cdr::read_value(reader, out, Field{})) return std::move(reader.status);
  return {};
}

}  // namespace icom::idl
