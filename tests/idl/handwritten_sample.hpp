#pragma once
// What the generator must write for tests/idl/sample.idl (the shape of idl/traits.hpp), by
// hand: the runtime's unit tests use it until the generator exists, and the generator's
// test compares its output's behaviour with it.

#include <icom/idl/message.hpp>

namespace t {
enum class Color : std::uint32_t { RED = 0, GREEN = 1, BLUE = 2 };
struct Inner {
  std::int16_t s{};
  double d{};
  friend bool operator==(const Inner&, const Inner&) = default;
};
struct Sample {
  std::uint8_t o{};
  double d{};
  std::string name{};
  std::vector<std::int32_t> v{};
  bool b{};
  ::t::Inner in{};
  std::array<float, 3> arr{};
  ::t::Color c{};
  std::string bs{};
  std::vector<::t::Inner> inners{};
  std::uint8_t last{};
  friend bool operator==(const Sample&, const Sample&) = default;
};
}  // namespace t

template <>
struct icom::idl::EnumTraits<::t::Color> {
  static constexpr std::string_view name = "t::Color";
  static constexpr std::array<::icom::idl::Enumerator, 3> values{{{"RED", 0}, {"GREEN", 1}, {"BLUE", 2}}};
};
template <>
struct icom::idl::Traits<::t::Inner> {
  static constexpr std::string_view name = "t::Inner";
  static constexpr std::string_view ros2_name = "";
  template <class Visitor, class Self>
  static constexpr void fields(Visitor&& visit, Self& self) {
    visit(::icom::idl::Field{"s"}, self.s);
    visit(::icom::idl::Field{"d"}, self.d);
  }
};
template <>
struct icom::idl::Traits<::t::Sample> {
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
ICOM_IDL_REGISTER(::t::Inner, t__Inner)
ICOM_IDL_REGISTER(::t::Sample, t__Sample)
