// describe<T>(): the run-time description built from Traits<T>::fields, its canonical spelling
// and hash; and the registry.

#include <gtest/gtest.h>

#include <atomic>
#include <thread>

#include "handwritten_sample.hpp"
#include "test_types.hpp"

namespace {

namespace idl = icom::idl;

const idl::MemberInfo& member(const idl::TypeInfo& type, std::string_view name) {
  for (const auto& m : type.members)
    if (m.name == name) return m;
  ADD_FAILURE() << "no member " << name << " in " << type.name;
  static const idl::MemberInfo none;
  return none;
}

TEST(IdlDescribe, SampleMembersKindsShapesAndBounds) {
  const auto type = idl::describe<t::Sample>();
  ASSERT_TRUE(type);
  EXPECT_EQ(type->name, "t::Sample");
  EXPECT_EQ(type->ros2_name, "");
  EXPECT_FALSE(type->fixed_size);
  ASSERT_EQ(type->members.size(), 11u);
  const char* names[] = {"o", "d", "name", "v", "b", "in", "arr", "c", "bs", "inners", "last"};
  for (std::size_t i = 0; i < 11; ++i) EXPECT_EQ(type->members[i].name, names[i]);

  EXPECT_EQ(member(*type, "o").kind, idl::Kind::octet_or_uint8);
  EXPECT_EQ(member(*type, "o").shape, idl::Shape::single);
  EXPECT_EQ(member(*type, "d").kind, idl::Kind::float64);
  EXPECT_EQ(member(*type, "name").kind, idl::Kind::string);
  EXPECT_EQ(member(*type, "name").string_bound, 0u);
  const auto& v = member(*type, "v");
  EXPECT_EQ(v.kind, idl::Kind::int32);
  EXPECT_EQ(v.shape, idl::Shape::sequence);
  EXPECT_EQ(v.length, 0u);
  EXPECT_EQ(member(*type, "b").kind, idl::Kind::boolean);
  const auto& in = member(*type, "in");
  EXPECT_EQ(in.kind, idl::Kind::structure);
  ASSERT_TRUE(in.type);
  EXPECT_EQ(in.type->name, "t::Inner");
  ASSERT_EQ(in.type->members.size(), 2u);
  EXPECT_EQ(in.type->members[0].kind, idl::Kind::int16);
  EXPECT_EQ(in.type->members[1].kind, idl::Kind::float64);
  EXPECT_TRUE(in.type->fixed_size);
  const auto& arr = member(*type, "arr");
  EXPECT_EQ(arr.kind, idl::Kind::float32);
  EXPECT_EQ(arr.shape, idl::Shape::array);
  EXPECT_EQ(arr.length, 3u);
  EXPECT_EQ(arr.dimensions, std::vector<std::uint32_t>{3});
  const auto& c = member(*type, "c");
  EXPECT_EQ(c.kind, idl::Kind::enumeration);
  ASSERT_TRUE(c.enumeration);
  EXPECT_EQ(c.enumeration->name, "t::Color");
  const std::vector<std::pair<std::string, std::uint32_t>> colors{{"RED", 0}, {"GREEN", 1}, {"BLUE", 2}};
  EXPECT_EQ(c.enumeration->values, colors);
  const auto& bs = member(*type, "bs");
  EXPECT_EQ(bs.kind, idl::Kind::string);
  EXPECT_EQ(bs.string_bound, 8u);
  EXPECT_EQ(bs.shape, idl::Shape::single);
  const auto& inners = member(*type, "inners");
  EXPECT_EQ(inners.kind, idl::Kind::structure);
  EXPECT_EQ(inners.shape, idl::Shape::sequence);
  EXPECT_EQ(inners.length, 2u);
  EXPECT_EQ(inners.string_bound, 0u);
  // Nested structs and enums are shared descriptions, not copies.
  EXPECT_EQ(inners.type, in.type);
  EXPECT_EQ(in.type, idl::describe<t::Inner>());
  EXPECT_EQ(member(*type, "last").kind, idl::Kind::octet_or_uint8);
}

TEST(IdlDescribe, WideKindsMultiDimensionalArraysAndSequencesOfBoundedStringsAndEnums) {
  const auto type = idl::describe<t::Wide>();
  EXPECT_EQ(member(*type, "ch").kind, idl::Kind::char8);
  EXPECT_EQ(member(*type, "i8").kind, idl::Kind::int8);
  EXPECT_EQ(member(*type, "u16").kind, idl::Kind::uint16);
  EXPECT_EQ(member(*type, "u32").kind, idl::Kind::uint32);
  EXPECT_EQ(member(*type, "i64").kind, idl::Kind::int64);
  EXPECT_EQ(member(*type, "u64").kind, idl::Kind::uint64);
  EXPECT_EQ(member(*type, "f").kind, idl::Kind::float32);
  const auto& grid = member(*type, "grid");
  EXPECT_EQ(grid.kind, idl::Kind::int32);
  EXPECT_EQ(grid.shape, idl::Shape::array);
  EXPECT_EQ(grid.length, 6u);
  EXPECT_EQ(grid.dimensions, (std::vector<std::uint32_t>{2, 3}));
  const auto& names = member(*type, "names");
  EXPECT_EQ(names.kind, idl::Kind::string);
  EXPECT_EQ(names.shape, idl::Shape::sequence);
  EXPECT_EQ(names.length, 0u);
  EXPECT_EQ(names.string_bound, 4u);
  const auto& colors = member(*type, "colors");
  EXPECT_EQ(colors.kind, idl::Kind::enumeration);
  EXPECT_EQ(colors.length, 3u);
  EXPECT_EQ(colors.enumeration, member(*idl::describe<t::Sample>(), "c").enumeration);
  EXPECT_FALSE(type->fixed_size);
  EXPECT_TRUE(idl::describe<pkg::msg::Point>()->fixed_size);
  EXPECT_EQ(idl::describe<pkg::msg::Point>()->ros2_name, "pkg::msg::dds_::Point_");
}

TEST(IdlDescribe, CanonicalSpellsNestedTypesOutAndHashIsItsFnv1a) {
  const auto type = idl::describe<t::Sample>();
  EXPECT_EQ(type->canonical(),
            "struct t::Sample{uint8 o;float64 d;string name;sequence<int32> v;boolean b;"
            "struct t::Inner{int16 s;float64 d;} in;float32 arr[3];enum t::Color{RED=0,GREEN=1,BLUE=2} c;"
            "string<8> bs;sequence<struct t::Inner{int16 s;float64 d;},2> inners;uint8 last;}");
  EXPECT_EQ(
      idl::describe<t::Wide>()->canonical(),
      "struct t::Wide{char ch;int8 i8;uint16 u16;uint32 u32;int64 i64;uint64 u64;float32 f;"
      "int32 grid[2][3];sequence<string<4>> names;sequence<enum t::Color{RED=0,GREEN=1,BLUE=2},3> colors;}");
  std::uint64_t fnv = 14695981039346656037ull;
  for (char ch : type->canonical()) {
    fnv ^= static_cast<unsigned char>(ch);
    fnv *= 1099511628211ull;
  }
  EXPECT_EQ(type->hash, fnv);
  EXPECT_NE(type->hash, idl::describe<t::Inner>()->hash);
}

TEST(IdlDescribe, HashChangesWithABoundOrANestedMember) {
  const auto sample = idl::describe<t::Sample>();
  const auto bound = idl::describe<bound_variant::Sample>();
  const auto nested = idl::describe<nested_variant::Sample>();
  EXPECT_EQ(bound->name, sample->name);
  EXPECT_NE(bound->hash, sample->hash);
  EXPECT_EQ(nested->name, sample->name);
  EXPECT_NE(nested->hash, sample->hash);
  EXPECT_NE(idl::describe<nested_variant::Inner>()->hash, idl::describe<t::Inner>()->hash);
  // Same definition, same hash: the description does not depend on the C++ type.
  EXPECT_EQ(sample->hash, idl::describe<t::Sample>()->hash);
}

TEST(IdlDescribe, BuiltOnceWhenManyThreadsAskFirst) {
  // A type no other test describes, so that the threads race on its first description.
  std::vector<std::shared_ptr<const idl::TypeInfo>> seen(8);
  std::atomic<bool> go{false};
  std::vector<std::thread> threads;
  for (std::size_t i = 0; i < seen.size(); ++i)
    threads.emplace_back([&, i] {
      while (!go.load()) std::this_thread::yield();
      seen[i] = idl::describe<nested_variant::Inner>();
    });
  go = true;
  for (auto& thread : threads) thread.join();
  for (const auto& s : seen) EXPECT_EQ(s, seen[0]);
}

TEST(IdlRegistry, FindsGeneratedTypesByNameAndRos2Name) {
  // handwritten_sample.hpp and test_types.hpp register their types when the program loads.
  const auto sample = idl::find_type("t::Sample");
  ASSERT_TRUE(sample);
  EXPECT_EQ(sample->hash, idl::describe<t::Sample>()->hash);
  EXPECT_EQ(sample->canonical(), idl::describe<t::Sample>()->canonical());
  // A copy (the registry outlives plugins), nested descriptions included.
  EXPECT_NE(sample.get(), idl::describe<t::Sample>().get());
  EXPECT_NE(sample->members[5].type.get(), idl::describe<t::Inner>().get());
  const auto point = idl::find_type("pkg::msg::dds_::Point_");
  ASSERT_TRUE(point);
  EXPECT_EQ(point->name, "pkg::msg::Point");
  EXPECT_EQ(idl::find_type("pkg::msg::Point"), point);
  EXPECT_EQ(idl::find_type("pkg::msg::Point", point->hash), point);
  EXPECT_FALSE(idl::find_type("pkg::msg::Point", point->hash + 1));
  EXPECT_FALSE(idl::find_type("t::Nothing"));
  EXPECT_FALSE(idl::find_type(""));  // types without a ROS 2 name are not found by ""
  const auto all = idl::registered_types();
  ASSERT_GE(all.size(), 4u);
  for (std::size_t i = 1; i < all.size(); ++i) EXPECT_LE(all[i - 1]->name, all[i]->name);
}

TEST(IdlRegistry, SameNameAnotherHashIsKeptBesideTheFirst) {
  const auto before = idl::registered_types().size();
  EXPECT_TRUE(idl::register_type<t::Sample>());  // same name and hash: a no-op
  EXPECT_EQ(idl::registered_types().size(), before);
  EXPECT_TRUE(idl::register_type<bound_variant::Sample>());
  EXPECT_TRUE(idl::register_type<bound_variant::Sample>());
  EXPECT_EQ(idl::registered_types().size(), before + 1);
  const auto first = idl::find_type("t::Sample");
  EXPECT_EQ(first->hash, idl::describe<t::Sample>()->hash);
  const auto exact = idl::find_type("t::Sample", idl::describe<bound_variant::Sample>()->hash);
  ASSERT_TRUE(exact);
  EXPECT_EQ(exact->members[8].string_bound, 9u);
}

TEST(IdlRegistry, ConcurrentRegistrationsAndLookups) {
  std::vector<std::thread> threads;
  std::atomic<int> failures{0};
  for (int i = 0; i < 4; ++i)
    threads.emplace_back([&] {
      for (int j = 0; j < 200; ++j) {
        if (!idl::register_type<nested_variant::Sample>()) ++failures;
        if (!idl::find_type("t::Inner")) ++failures;
        if (idl::registered_types().empty()) ++failures;
      }
    });
  for (auto& thread : threads) thread.join();
  EXPECT_EQ(failures.load(), 0);
  const auto nested = idl::find_type("t::Sample", idl::describe<nested_variant::Sample>()->hash);
  ASSERT_TRUE(nested);
  EXPECT_EQ(nested->members[5].type->members[0].kind, idl::Kind::int32);
}

}  // namespace
