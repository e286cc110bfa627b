// The dynamic CDR codec (idl/dynamic.hpp): XCDR1 bodies of a described type, read into and
// written from Value trees, with the checks of the static codec (idl/cdr.hpp).
//
// Errors are those of the static codec (idl/cdr_codec.hpp), found in the same order at the
// same offsets, so that both codecs give the same verdict on every body: the offset of a value
// that does not fit is where the reader stood before aligning for it; a string's or sequence's
// refusal (of its length, count or bound) is at its length or count word; a bad bool or enum
// at the value. Writing: the output's size when the member was reached.

#include "icom/idl/dynamic.hpp"

#include <algorithm>
#include <bit>
#include <cfloat>
#include <cmath>
#include <limits>

namespace icom::idl {
namespace {

std::size_t primitive_size(Kind kind) {
  switch (kind) {
    case Kind::boolean:
    case Kind::char8:
    case Kind::octet_or_uint8:
    case Kind::int8: return 1;
    case Kind::int16:
    case Kind::uint16: return 2;
    case Kind::int32:
    case Kind::uint32:
    case Kind::float32:
    case Kind::enumeration:
    case Kind::string: return 4;  // a string's length word
    case Kind::int64:
    case Kind::uint64:
    case Kind::float64: return 8;
    case Kind::structure: return 1;
  }
  return 1;
}

constexpr std::uint64_t kHuge = std::uint64_t{1} << 62;  // saturation: more than any body

std::uint64_t saturating_mul(std::uint64_t a, std::uint64_t b) {
  if (a != 0 && b > kHuge / a) return kHuge;
  return std::min(a * b, kHuge);
}

std::uint64_t min_struct_size(const TypeInfo& type, int depth);

// The fewest bytes one element of `member` takes on the wire (a lower bound, padding left out):
// what a claimed count is checked against before anything is allocated for it.
std::uint64_t min_element_size(const MemberInfo& member, int depth) {
  switch (member.kind) {
    case Kind::string: return 5;  // length word and NUL
    case Kind::structure: return member.type && depth < 64 ? min_struct_size(*member.type, depth + 1) : 0;
    default: return primitive_size(member.kind);
  }
}

std::uint64_t min_struct_size(const TypeInfo& type, int depth) {
  std::uint64_t total = 0;
  for (const MemberInfo& member : type.members) {
    std::uint64_t size = 4;  // a sequence's count
    if (member.shape == Shape::single) size = min_element_size(member, depth);
    if (member.shape == Shape::array) size = saturating_mul(member.length, min_element_size(member, depth));
    total = std::min(total + size, kHuge);
  }
  return std::max<std::uint64_t>(1, total);  // as the static codec: never 0
}

// How the static codec nests an array's (or a sequence's) elements: the array's dimensions
// when they multiply to its length, else one dimension.
std::span<const std::uint32_t> dimensions_of(const MemberInfo& member, const std::uint32_t& count) {
  if (member.shape == Shape::array && !member.dimensions.empty()) {
    std::uint64_t product = 1;
    for (std::uint32_t dimension : member.dimensions) product *= dimension;
    if (product == count && product != 0) return member.dimensions;
  }
  return {&count, 1};
}

std::size_t align_of(Kind kind) {
  return std::min<std::size_t>(primitive_size(kind), 8);
}

// Values copied as their bytes: every primitive but bool (checked) and enums (checked).
bool is_block(Kind kind) {
  return kind != Kind::boolean && kind != Kind::string && kind != Kind::enumeration &&
         kind != Kind::structure;
}

// float32 members are doubles in a Value. The hardware's conversions quiet a signalling NaN;
// these keep a NaN's bits, so that a float written back is the float read (as the static codec,
// which copies bytes).
double float_to_double(std::uint32_t bits) {
  if ((bits & 0x7F800000u) == 0x7F800000u && (bits & 0x007FFFFFu) != 0) {
    const std::uint64_t sign = std::uint64_t{bits >> 31} << 63;
    return std::bit_cast<double>(sign | (std::uint64_t{0x7FF} << 52) |
                                 (std::uint64_t{bits & 0x007FFFFFu} << 29));
  }
  return double{std::bit_cast<float>(bits)};
}

std::uint32_t double_to_float(double value) {
  if (std::isnan(value)) {
    const auto bits = std::bit_cast<std::uint64_t>(value);
    auto payload = static_cast<std::uint32_t>((bits >> 29) & 0x007FFFFFu);
    if (payload == 0) payload = 0x00400000u;  // a NaN whose payload is all below a float's: quiet NaN
    return static_cast<std::uint32_t>(bits >> 63) << 31 | 0x7F800000u | payload;
  }
  return std::bit_cast<std::uint32_t>(static_cast<float>(value));
}

// The dotted path of the member being read or written: `inners[1].d`.
class Path {
 public:
  std::size_t push_member(const std::string& name) {
    const std::size_t mark = text_.size();
    if (!text_.empty()) text_ += '.';
    text_ += name;
    return mark;
  }
  // Element `flat` of an array of `dimensions` (outermost first) as `[i][j]`, its first
  // `levels` indices only.
  std::size_t push_element(std::uint64_t flat, std::span<const std::uint32_t> dimensions,
                           std::size_t levels) {
    const std::size_t mark = text_.size();
    std::uint64_t inner = 1;
    for (std::uint32_t dimension : dimensions) inner *= dimension;
    for (std::size_t level = 0; level < levels && level < dimensions.size(); ++level) {
      inner /= dimensions[level];
      text_ += '[';
      text_ += std::to_string(flat / inner % dimensions[level]);
      text_ += ']';
    }
    return mark;
  }
  void pop(std::size_t mark) { text_.resize(mark); }
  const std::string& text() const { return text_; }

 private:
  std::string text_;
};

class Reader {
 public:
  explicit Reader(std::span<const std::byte> in) : in_(in) {}

  bool read_struct(const TypeInfo& type, Value& out, int depth) {
    if (depth > 64) return fail(CdrError::bad_value, pos_);
    Value::Members members;
    members.reserve(type.members.size());
    for (const MemberInfo& member : type.members) {
      const std::size_t mark = path_.push_member(member.name);
      members.emplace_back(member.name, Value{});
      if (!read_member(member, members.back().second, depth)) return false;
      path_.pop(mark);
    }
    out.data = std::move(members);
    return true;
  }

  CdrStatus status() const { return status_; }

 private:
  bool fail(CdrError error, std::size_t offset) {
    status_ = CdrStatus{error, std::min(offset, in_.size()), path_.text()};
    return false;
  }

  std::size_t remaining() const { return in_.size() - pos_; }

  // Aligns to `alignment` relative to the body's start and checks that `size` bytes follow.
  bool need(std::size_t alignment, std::size_t size) {
    const std::size_t aligned = (pos_ + alignment - 1) / alignment * alignment;
    if (aligned > in_.size() || in_.size() - aligned < size) return fail(CdrError::truncated, pos_);
    pos_ = aligned;
    return true;
  }

  std::uint64_t take(std::size_t size) {
    std::uint64_t value = 0;
    for (std::size_t i = 0; i < size; ++i)
      value |= std::uint64_t{std::to_integer<std::uint8_t>(in_[pos_ + i])} << (8 * i);
    pos_ += size;
    return value;
  }

  bool read_count(std::uint32_t& count) {
    if (!need(4, 4)) return false;
    count = static_cast<std::uint32_t>(take(4));
    return true;
  }

  bool read_member(const MemberInfo& member, Value& out, int depth) {
    if (member.shape == Shape::single) return read_element(member, out, depth);
    std::size_t count_at = pos_;
    std::uint64_t count = member.length;
    if (member.shape == Shape::sequence) {
      std::uint32_t claimed = 0;
      if (!read_count(claimed)) return false;
      count_at = pos_ - 4;
      if (member.length != 0 && claimed > member.length) return fail(CdrError::over_bound, count_at);
      count = claimed;
    }
    // Before allocating: could the bytes left hold that many elements at all? A sequence that
    // claims more is refused at its count; an array (whose length is the type's) is read
    // element by element without reserving, so that it fails where the static codec does.
    const std::uint64_t least =
        saturating_mul(count, std::max<std::uint64_t>(1, min_element_size(member, depth)));
    const bool fits = least <= remaining();
    if (!fits && member.shape == Shape::sequence) return fail(CdrError::truncated, count_at);
    const auto length = static_cast<std::uint32_t>(count);
    const std::span<const std::uint32_t> dimensions = dimensions_of(member, length);
    const std::uint64_t row = dimensions.back();
    Value::List list;
    if (fits) list.reserve(static_cast<std::size_t>(count));
    for (std::uint64_t i = 0; i < count; ++i) {
      // Primitives other than bool are one block per innermost row to the static codec:
      // checked as a whole, refused at the row (`grid[1]`, or the member), not at an element.
      if (is_block(member.kind) && i % row == 0) {
        const std::size_t mark = path_.push_element(i, dimensions, dimensions.size() - 1);
        if (!need(align_of(member.kind), row * primitive_size(member.kind))) return false;
        path_.pop(mark);
      }
      const std::size_t mark = path_.push_element(i, dimensions, dimensions.size());
      list.emplace_back();
      if (!read_element(member, list.back(), depth)) return false;
      path_.pop(mark);
    }
    out.data = std::move(list);
    return true;
  }

  bool read_element(const MemberInfo& member, Value& out, int depth) {
    switch (member.kind) {
      case Kind::structure:
        if (!member.type) return fail(CdrError::bad_value, pos_);
        return read_struct(*member.type, out, depth + 1);
      case Kind::string: return read_string(member.string_bound, out);
      case Kind::enumeration: {
        if (!need(4, 4)) return false;
        const std::size_t at = pos_;
        const auto value = static_cast<std::uint32_t>(take(4));
        if (member.enumeration)
          for (const auto& [name, enumerator] : member.enumeration->values)
            if (enumerator == value) {
              out.data = name;
              return true;
            }
        return fail(CdrError::bad_enum, at);
      }
      default: break;
    }
    const std::size_t size = primitive_size(member.kind);
    if (!need(align_of(member.kind), size)) return false;
    const std::size_t at = pos_;
    const std::uint64_t bits = take(size);
    switch (member.kind) {
      case Kind::boolean:
        if (bits > 1) return fail(CdrError::bad_bool, at);
        out.data = bits == 1;
        break;
      case Kind::char8: out.data = std::string(1, static_cast<char>(bits)); break;
      case Kind::octet_or_uint8:
      case Kind::uint16:
      case Kind::uint32:
      case Kind::uint64: out.data = bits; break;
      case Kind::int8: out.data = std::int64_t{static_cast<std::int8_t>(bits)}; break;
      case Kind::int16: out.data = std::int64_t{static_cast<std::int16_t>(bits)}; break;
      case Kind::int32: out.data = std::int64_t{static_cast<std::int32_t>(bits)}; break;
      case Kind::int64: out.data = static_cast<std::int64_t>(bits); break;
      case Kind::float32: out.data = float_to_double(static_cast<std::uint32_t>(bits)); break;
      case Kind::float64: out.data = std::bit_cast<double>(bits); break;
      default: return fail(CdrError::bad_value, at);
    }
    return true;
  }

  bool read_string(std::uint32_t bound, Value& out) {
    std::uint32_t length = 0;
    if (!read_count(length)) return false;
    const std::size_t at = pos_ - 4;
    if (length == 0) return fail(CdrError::bad_string, at);
    if (length > remaining()) return fail(CdrError::truncated, at);
    if (bound != 0 && length - 1 > bound) return fail(CdrError::over_bound, at);
    if (in_[pos_ + length - 1] != std::byte{0}) return fail(CdrError::bad_string, at);
    out.data = std::string(reinterpret_cast<const char*>(in_.data() + pos_), length - 1);
    pos_ += length;
    return true;
  }

  std::span<const std::byte> in_;
  std::size_t pos_ = 0;
  Path path_;
  CdrStatus status_;
};

class Writer {
 public:
  explicit Writer(std::vector<std::byte>& out) : out_(out) {}

  // `in` null or monostate: the zero value.
  bool write_struct(const TypeInfo& type, const Value* in, int depth) {
    if (depth > 64) return fail(CdrError::bad_value);
    const Value::Members* given = nullptr;
    if (in != nullptr && !std::holds_alternative<std::monostate>(in->data)) {
      given = std::get_if<Value::Members>(&in->data);
      if (given == nullptr) return fail(CdrError::bad_value);
      for (std::size_t i = 0; i < given->size(); ++i) {
        const std::string& name = (*given)[i].first;
        const bool known = std::any_of(type.members.begin(), type.members.end(),
                                       [&](const MemberInfo& m) { return m.name == name; });
        const bool repeated = std::any_of(given->begin(), given->begin() + static_cast<std::ptrdiff_t>(i),
                                          [&](const auto& earlier) { return earlier.first == name; });
        if (!known || repeated) {
          const std::size_t mark = path_.push_member(name);
          fail(CdrError::bad_value);
          path_.pop(mark);
          return false;
        }
      }
    }
    for (const MemberInfo& member : type.members) {
      const Value* value = nullptr;
      if (given != nullptr)
        for (const auto& [name, v] : *given)
          if (name == member.name) value = &v;
      const std::size_t mark = path_.push_member(member.name);
      if (!write_member(member, value, depth)) return false;
      path_.pop(mark);
    }
    return true;
  }

  CdrStatus status() const { return status_; }

 private:
  bool fail(CdrError error) {
    status_ = CdrStatus{error, out_.size(), path_.text()};
    return false;
  }

  static bool is_zero(const Value* in) {
    return in == nullptr || std::holds_alternative<std::monostate>(in->data);
  }

  void put(std::uint64_t bits, std::size_t size) {
    const std::size_t alignment = std::min<std::size_t>(size, 8);
    while (out_.size() % alignment != 0) out_.push_back(std::byte{0});
    for (std::size_t i = 0; i < size; ++i) out_.push_back(static_cast<std::byte>((bits >> (8 * i)) & 0xFF));
  }

  bool write_member(const MemberInfo& member, const Value* in, int depth) {
    if (member.shape == Shape::single) return write_element(member, in, depth);
    const Value::List* list = nullptr;
    if (!is_zero(in)) {
      list = std::get_if<Value::List>(&in->data);
      if (list == nullptr) return fail(CdrError::bad_value);
    }
    const std::size_t given = list != nullptr ? list->size() : 0;
    std::size_t count = given;
    if (member.shape == Shape::array) {
      if (list != nullptr && given != member.length) return fail(CdrError::bad_value);
      count = member.length;
    } else {
      if (member.length != 0 && given > member.length) return fail(CdrError::over_bound);
      if (given > std::numeric_limits<std::uint32_t>::max()) return fail(CdrError::bad_value);
      put(given, 4);
    }
    const auto length = static_cast<std::uint32_t>(count);
    const std::span<const std::uint32_t> dimensions = dimensions_of(member, length);
    for (std::size_t i = 0; i < count; ++i) {
      const std::size_t mark = path_.push_element(i, dimensions, dimensions.size());
      if (!write_element(member, list != nullptr ? &(*list)[i] : nullptr, depth)) return false;
      path_.pop(mark);
    }
    return true;
  }

  // Integers of either signedness within [low, high].
  bool integer(const Value* in, std::int64_t low, std::uint64_t high, std::uint64_t& bits) {
    if (is_zero(in)) {
      bits = 0;
      return true;
    }
    if (const auto* s = std::get_if<std::int64_t>(&in->data)) {
      if (*s < low || (*s >= 0 && static_cast<std::uint64_t>(*s) > high)) return fail(CdrError::bad_value);
      bits = static_cast<std::uint64_t>(*s);
      return true;
    }
    if (const auto* u = std::get_if<std::uint64_t>(&in->data)) {
      if (*u > high) return fail(CdrError::bad_value);
      bits = *u;
      return true;
    }
    return fail(CdrError::bad_value);
  }

  bool floating(const Value* in, double& value) {
    if (is_zero(in)) {
      value = 0.0;
      return true;
    }
    if (const auto* d = std::get_if<double>(&in->data)) {
      value = *d;
    } else if (const auto* s = std::get_if<std::int64_t>(&in->data)) {
      value = static_cast<double>(*s);
    } else if (const auto* u = std::get_if<std::uint64_t>(&in->data)) {
      value = static_cast<double>(*u);
    } else {
      return fail(CdrError::bad_value);
    }
    return true;
  }

  bool write_element(const MemberInfo& member, const Value* in, int depth) {
    std::uint64_t bits = 0;
    switch (member.kind) {
      case Kind::structure:
        if (!member.type) return fail(CdrError::bad_value);
        return write_struct(*member.type, in, depth + 1);
      case Kind::string: {
        std::string_view text;
        if (!is_zero(in)) {
          const auto* s = std::get_if<std::string>(&in->data);
          if (s == nullptr) return fail(CdrError::bad_value);
          text = *s;
        }
        if (member.string_bound != 0 && text.size() > member.string_bound) return fail(CdrError::over_bound);
        if (text.size() >= std::numeric_limits<std::uint32_t>::max()) return fail(CdrError::bad_value);
        put(text.size() + 1, 4);
        for (char c : text) out_.push_back(static_cast<std::byte>(c));
        out_.push_back(std::byte{0});
        return true;
      }
      case Kind::enumeration: {
        const bool has_values = member.enumeration && !member.enumeration->values.empty();
        if (is_zero(in)) {
          put(has_values ? member.enumeration->values.front().second : 0, 4);
          return true;
        }
        const auto* s = std::get_if<std::string>(&in->data);
        if (s == nullptr || !has_values) return fail(CdrError::bad_value);
        for (const auto& [name, value] : member.enumeration->values)
          if (name == *s) {
            put(value, 4);
            return true;
          }
        return fail(CdrError::bad_value);
      }
      case Kind::boolean:
        if (!is_zero(in)) {
          const auto* b = std::get_if<bool>(&in->data);
          if (b == nullptr) return fail(CdrError::bad_value);
          bits = *b ? 1 : 0;
        }
        break;
      case Kind::char8:
        if (!is_zero(in)) {
          const auto* s = std::get_if<std::string>(&in->data);
          if (s == nullptr || s->size() != 1) return fail(CdrError::bad_value);
          bits = static_cast<unsigned char>((*s)[0]);
        }
        break;
      case Kind::octet_or_uint8:
        if (!integer(in, 0, 0xFF, bits)) return false;
        break;
      case Kind::uint16:
        if (!integer(in, 0, 0xFFFF, bits)) return false;
        break;
      case Kind::uint32:
        if (!integer(in, 0, 0xFFFFFFFF, bits)) return false;
        break;
      case Kind::uint64:
        if (!integer(in, 0, std::numeric_limits<std::uint64_t>::max(), bits)) return false;
        break;
      case Kind::int8:
        if (!integer(in, -128, 127, bits)) return false;
        break;
      case Kind::int16:
        if (!integer(in, -32768, 32767, bits)) return false;
        break;
      case Kind::int32:
        if (!integer(in, std::numeric_limits<std::int32_t>::min(), std::numeric_limits<std::int32_t>::max(),
                     bits))
          return false;
        break;
      case Kind::int64:
        if (!integer(in, std::numeric_limits<std::int64_t>::min(), std::numeric_limits<std::int64_t>::max(),
                     bits))
          return false;
        break;
      case Kind::float32: {
        double value = 0.0;
        if (!floating(in, value)) return false;
        if (std::isfinite(value) && std::fabs(value) > double{FLT_MAX}) return fail(CdrError::bad_value);
        bits = double_to_float(value);
        break;
      }
      case Kind::float64: {
        double value = 0.0;
        if (!floating(in, value)) return false;
        bits = std::bit_cast<std::uint64_t>(value);
        break;
      }
    }
    put(bits, primitive_size(member.kind));
    return true;
  }

  std::vector<std::byte>& out_;
  Path path_;
  CdrStatus status_;
};

}  // namespace

CdrStatus dynamic_read(const TypeInfo& type, std::span<const std::byte> in, Value& out) {
  Reader reader(in);
  if (!reader.read_struct(type, out, 0)) return reader.status();
  return {};
}

CdrStatus dynamic_write(const TypeInfo& type, const Value& in, std::vector<std::byte>& out) {
  out.clear();
  Writer writer(out);
  if (!writer.write_struct(type, &in, 0)) {
    out.clear();
    return writer.status();
  }
  return {};
}

}  // namespace icom::idl
