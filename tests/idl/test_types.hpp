#pragma once
// More hand-written generated types (the shape of idl/traits.hpp) for the runtime's tests:
//  - t::Wide: the kinds and shapes t::Sample lacks (char, int8, uint16, uint32, (u)int64,
//    float, a 2x3 array, sequences of bounded strings and of enums);
//  - variants of t::Sample under the same IDL name, as another build could define it: with
//    another string bound (bound_variant) and with another nested member (nested_variant).
//    They are not registered at load: the registry tests register them themselves.
//
//   module t { struct Wide { char ch; int8 i8; uint16 u16; uint32 u32; int64 i64; uint64 u64;
//     float f; long grid[2][3]; sequence<string<4>> names; sequence<Color, 3> colors; }; };

#include <icom/idl/message.hpp>

#include "handwritten_sample.hpp"

namespace t {
struct Wide {
  char ch{};
  std::int8_t i8{};
  std::uint16_t u16{};
  std::uint32_t u32{};
  std::int64_t i64{};
  std::uint64_t u64{};
  float f{};
  std::array<std::array<std::int32_t, 3>, 2> grid{};
  std::vector<std::string> names{};
  std::vector<::t::Color> colors{};
  friend bool operator==(const Wide&, const Wide&) = default;
};
}  // namespace t

template <>
struct icom::idl::Traits<::t::Wide> {
  static constexpr std::string_view name = "t::Wide";
  static constexpr std::string_view ros2_name = "";
  template <class Visitor, class Self>
  static constexpr void fields(Visitor&& visit, Self& self) {
    visit(::icom::idl::Field{"ch"}, self.ch);
    visit(::icom::idl::Field{"i8"}, self.i8);
    visit(::icom::idl::Field{"u16"}, self.u16);
    visit(::icom::idl::Field{"u32"}, self.u32);
    visit(::icom::idl::Field{"i64"}, self.i64);
    visit(::icom::idl::Field{"u64"}, self.u64);
    visit(::icom::idl::Field{"f"}, self.f);
    visit(::icom::idl::Field{"grid"}, self.grid);
    visit(::icom::idl::Field{"names", 0, 4}, self.names);
    visit(::icom::idl::Field{"colors", 3, 0}, self.colors);
  }
};
ICOM_IDL_REGISTER(::t::Wide, t__Wide)

// A ROS-shaped type, for lookups by the ROS 2 DDS name.
namespace pkg::msg {
struct Point {
  double x{};
  double y{};
  friend bool operator==(const Point&, const Point&) = default;
};
}  // namespace pkg::msg
template <>
struct icom::idl::Traits<::pkg::msg::Point> {
  static constexpr std::string_view name = "pkg::msg::Point";
  static constexpr std::string_view ros2_name = "pkg::msg::dds_::Point_";
  template <class Visitor, class Self>
  static constexpr void fields(Visitor&& visit, Self& self) {
    visit(::icom::idl::Field{"x"}, self.x);
    visit(::icom::idl::Field{"y"}, self.y);
  }
};
ICOM_IDL_REGISTER(::pkg::msg::Point, pkg__msg__Point)

namespace bound_variant {
// t::Sample with `string<9> bs` instead of `string<8> bs`.
struct Sample : ::t::Sample {};
}  // namespace bound_variant
template <>
struct icom::idl::Traits<::bound_variant::Sample> {
  static constexpr std::string_view name = "t::Sample";
  static constexpr std::string_view ros2_name = "";
  template <class Visitor, class Self>
  static constexpr void fields(Visitor&& visit, Self& self) {
    visit(::icom::idl::Field{"o"}, self.o);
    visit(::icom::idl::Field{"d"}, self.d);
    visit(::icom::idl::Field{"name"}, self.name);
    visit(::icom::idl::Field{"v"}, self.v);
    visit(::icom::idl::Field{"b"}, self.b);
    visit(::icom::idl::Field{"in"}, self.in);
    visit(::icom::idl::Field{"arr"}, self.arr);
    visit(::icom::idl::Field{"c"}, self.c);
    visit(::icom::idl::Field{"bs", 0, 9}, self.bs);
    visit(::icom::idl::Field{"inners", 2, 0}, self.inners);
    visit(::icom::idl::Field{"last"}, self.last);
  }
};

namespace nested_variant {
// t::Inner with `long s` instead of `short s`, and t::Sample over it (nothing else changed).
struct Inner {
  std::int32_t s{};
  double d{};
};
struct Sample {
  std::uint8_t o{};
  double d{};
  std::string name{};
  std::vector<std::int32_t> v{};
  bool b{};
  Inner in{};
  std::array<float, 3> arr{};
  ::t::Color c{};
  std::string bs{};
  std::vector<Inner> inners{};
  std::uint8_t last{};
};
}  // namespace nested_variant
template <>
struct icom::idl::Traits<::nested_variant::Inner> {
  static constexpr std::string_view name = "t::Inner";
  static constexpr std::string_view ros2_name = "";
  template <class Visitor, class Self>
  static constexpr void fields(Visitor&& visit, Self& self) {
    visit(::icom::idl::Field{"s"}, self.s);
    visit(::icom::idl::Field{"d"}, self.d);
  }
};
template <>
struct icom::idl::Traits<::nested_variant::Sample> {
  static constexpr std::string_view name = "t::Sample";
  static constexpr std::string_view ros2_name = "";
  template <class Visitor, class Self>
  static constexpr void fields(Visitor&& visit, Self& self) {
    visit(::icom::idl::Field{"o"}, self.o);
    visit(::icom::idl::Field{"d"}, self.d);
    visit(::icom::idl::Field{"name"}, self.name);
    visit(::icom::idl::Field{"v"}, self.v);
    visit(::icom::idl::Field{"b"}, self.b);
    visit(::icom::idl::Field{"in"}, self.in);
    visit(::icom::idl::Field{"arr"}, self.arr);
    visit(::icom::idl::Field{"c"}, self.c);
    visit(::icom::idl::Field{"bs", 0, 8}, self.bs);
    visit(::icom::idl::Field{"inners", 2, 0}, self.inners);
    visit(::icom::idl::Field{"last"}, self.last);
  }
};
