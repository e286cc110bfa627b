#pragma once
// The byte vector of issue 16's research (§3: what Cyclone DDS 0.10.2 wrote for t::Sample as
// XCDR1), its expected dynamic Value, and helpers to compare and print Values.

#include <icom/idl/dynamic.hpp>

#include <array>
#include <bit>
#include <cstddef>
#include <cstdint>
#include <span>
#include <sstream>
#include <string>
#include <vector>

namespace idl_test {

namespace idl = icom::idl;

// o=0xAA d=1.0 name="abc" v={7,8} b=true in={3,-1.0} arr={1,2,3} c=BLUE bs="xy"
// inners={{5,2.5}} last=0xBB; header 00 01 00 03: little-endian XCDR1, 3 bytes of end padding.
inline constexpr std::array<std::uint8_t, 96> kSampleXcdr1{
    0x00, 0x01, 0x00, 0x03, 0xaa, 0x00, 0x00, 0x00, 0x00, 0x00, 0x00, 0x00, 0x00, 0x00, 0x00, 0x00,
    0x00, 0x00, 0xf0, 0x3f, 0x04, 0x00, 0x00, 0x00, 0x61, 0x62, 0x63, 0x00, 0x02, 0x00, 0x00, 0x00,
    0x07, 0x00, 0x00, 0x00, 0x08, 0x00, 0x00, 0x00, 0x01, 0x00, 0x03, 0x00, 0x00, 0x00, 0x00, 0x00,
    0x00, 0x00, 0xf0, 0xbf, 0x00, 0x00, 0x80, 0x3f, 0x00, 0x00, 0x00, 0x40, 0x00, 0x00, 0x40, 0x40,
    0x02, 0x00, 0x00, 0x00, 0x03, 0x00, 0x00, 0x00, 0x78, 0x79, 0x00, 0x00, 0x01, 0x00, 0x00, 0x00,
    0x05, 0x00, 0x00, 0x00, 0x00, 0x00, 0x00, 0x00, 0x00, 0x00, 0x04, 0x40, 0xbb, 0x00, 0x00, 0x00,
};
inline constexpr std::size_t kHeaderSize = 4;
inline constexpr std::size_t kEndPadding = 3;  // the header's options
/// The body without its end padding: what a writer produces.
inline constexpr std::size_t kBodySize = kSampleXcdr1.size() - kHeaderSize - kEndPadding;  // 89

inline std::vector<std::byte> sample_body() {
  std::vector<std::byte> body;
  for (std::size_t i = kHeaderSize; i < kSampleXcdr1.size(); ++i) body.push_back(std::byte{kSampleXcdr1[i]});
  return body;
}

inline idl::Value v(bool b) {
  return idl::Value{b};
}
inline idl::Value vi(std::int64_t i) {
  return idl::Value{i};
}
inline idl::Value vu(std::uint64_t u) {
  return idl::Value{u};
}
inline idl::Value vd(double d) {
  return idl::Value{d};
}
inline idl::Value vs(std::string s) {
  return idl::Value{std::move(s)};
}
inline idl::Value list(idl::Value::List l) {
  return idl::Value{std::move(l)};
}
inline idl::Value members(idl::Value::Members m) {
  return idl::Value{std::move(m)};
}

inline idl::Value sample_value() {
  return members({
      {"o", vu(0xAA)},
      {"d", vd(1.0)},
      {"name", vs("abc")},
      {"v", list({vi(7), vi(8)})},
      {"b", v(true)},
      {"in", members({{"s", vi(3)}, {"d", vd(-1.0)}})},
      {"arr", list({vd(1.0), vd(2.0), vd(3.0)})},
      {"c", vs("BLUE")},
      {"bs", vs("xy")},
      {"inners", list({members({{"s", vi(5)}, {"d", vd(2.5)}})})},
      {"last", vu(0xBB)},
  });
}

/// Structural equality; doubles bit for bit (so NaNs compare equal to themselves).
inline bool same(const idl::Value& a, const idl::Value& b) {
  if (a.data.index() != b.data.index()) return false;
  if (const auto* x = std::get_if<double>(&a.data))
    return std::bit_cast<std::uint64_t>(*x) == std::bit_cast<std::uint64_t>(std::get<double>(b.data));
  if (const auto* x = std::get_if<idl::Value::List>(&a.data)) {
    const auto& y = std::get<idl::Value::List>(b.data);
    if (x->size() != y.size()) return false;
    for (std::size_t i = 0; i < x->size(); ++i)
      if (!same((*x)[i], y[i])) return false;
    return true;
  }
  if (const auto* x = std::get_if<idl::Value::Members>(&a.data)) {
    const auto& y = std::get<idl::Value::Members>(b.data);
    if (x->size() != y.size()) return false;
    for (std::size_t i = 0; i < x->size(); ++i)
      if ((*x)[i].first != y[i].first || !same((*x)[i].second, y[i].second)) return false;
    return true;
  }
  if (const auto* x = std::get_if<bool>(&a.data)) return *x == std::get<bool>(b.data);
  if (const auto* x = std::get_if<std::int64_t>(&a.data)) return *x == std::get<std::int64_t>(b.data);
  if (const auto* x = std::get_if<std::uint64_t>(&a.data)) return *x == std::get<std::uint64_t>(b.data);
  if (const auto* x = std::get_if<std::string>(&a.data)) return *x == std::get<std::string>(b.data);
  return true;  // both monostate
}

inline void print(std::ostream& out, const idl::Value& value) {
  if (std::holds_alternative<std::monostate>(value.data)) out << "(none)";
  if (const auto* x = std::get_if<bool>(&value.data)) out << (*x ? "true" : "false");
  if (const auto* x = std::get_if<std::int64_t>(&value.data)) out << *x;
  if (const auto* x = std::get_if<std::uint64_t>(&value.data)) out << *x << 'u';
  if (const auto* x = std::get_if<double>(&value.data)) out << *x;
  if (const auto* x = std::get_if<std::string>(&value.data)) out << '"' << *x << '"';
  if (const auto* x = std::get_if<idl::Value::List>(&value.data)) {
    out << '[';
    for (std::size_t i = 0; i < x->size(); ++i) {
      if (i != 0) out << ", ";
      print(out, (*x)[i]);
    }
    out << ']';
  }
  if (const auto* x = std::get_if<idl::Value::Members>(&value.data)) {
    out << '{';
    for (std::size_t i = 0; i < x->size(); ++i) {
      if (i != 0) out << ", ";
      out << (*x)[i].first << ": ";
      print(out, (*x)[i].second);
    }
    out << '}';
  }
}

inline std::string text(const idl::Value& value) {
  std::ostringstream out;
  print(out, value);
  return out.str();
}

}  // namespace idl_test
