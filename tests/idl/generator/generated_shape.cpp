// Compile-time checks of the generator's output (icom_add_messages on tests/idl/sample.idl,
// idl/gen_test/msg/*.idl and the shipped icom/msg): member types, initialisers, traits, enum
// traits, constants, trivially copyable fixed-size types. Compiling this file is the test
// (CMakeLists.txt builds it on every build, and into the runtime test program).
#include <sample.hpp>

#include <builtin_interfaces/msg/Time.hpp>
#include <example_interfaces/srv/AddTwoInts.hpp>
#include <gen_test/msg/Features.hpp>
#include <gen_test/msg/User.hpp>
#include <geometry_msgs/msg/Point.hpp>
#include <geometry_msgs/msg/Pose.hpp>
#include <geometry_msgs/msg/PoseStamped.hpp>
#include <geometry_msgs/msg/PoseWithCovariance.hpp>
#include <geometry_msgs/msg/Quaternion.hpp>
#include <geometry_msgs/msg/Transform.hpp>
#include <geometry_msgs/msg/TransformStamped.hpp>
#include <geometry_msgs/msg/Twist.hpp>
#include <geometry_msgs/msg/TwistStamped.hpp>
#include <geometry_msgs/msg/TwistWithCovariance.hpp>
#include <geometry_msgs/msg/Vector3.hpp>
#include <nav_msgs/msg/Odometry.hpp>
#include <sensor_msgs/msg/CameraInfo.hpp>
#include <sensor_msgs/msg/Image.hpp>
#include <sensor_msgs/msg/Imu.hpp>
#include <sensor_msgs/msg/PointCloud2.hpp>
#include <sensor_msgs/msg/PointField.hpp>
#include <sensor_msgs/msg/RegionOfInterest.hpp>
#include <std_msgs/msg/Header.hpp>
#include <std_msgs/msg/String.hpp>
#include <std_srvs/srv/SetBool.hpp>
#include <stereo_msgs/msg/DisparityImage.hpp>
#include <type_traits>

namespace {
template <class A, class B>
constexpr bool same = std::is_same_v<A, B>;
using icom::idl::Traits;

// ---- tests/idl/sample.idl: the shape of tests/idl/handwritten_sample.hpp --------------------
static_assert(same<decltype(t::Sample::o), std::uint8_t>);
static_assert(same<decltype(t::Sample::d), double>);
static_assert(same<decltype(t::Sample::name), std::string>);
static_assert(same<decltype(t::Sample::v), std::vector<std::int32_t>>);
static_assert(same<decltype(t::Sample::b), bool>);
static_assert(same<decltype(t::Sample::in), t::Inner>);
static_assert(same<decltype(t::Sample::arr), std::array<float, 3>>);
static_assert(same<decltype(t::Sample::c), t::Color>);
static_assert(same<decltype(t::Sample::bs), std::string>);
static_assert(same<decltype(t::Sample::inners), std::vector<t::Inner>>);
static_assert(same<decltype(t::Sample::last), std::uint8_t>);
static_assert(same<decltype(t::Inner::s), std::int16_t>);
static_assert(same<std::underlying_type_t<t::Color>, std::uint32_t>);
static_assert(std::is_trivially_copyable_v<t::Inner>);
static_assert(!std::is_trivially_copyable_v<t::Sample>);
static_assert(icom::idl::Struct<t::Sample> && icom::idl::Variable<t::Sample>);
static_assert(icom::idl::Struct<t::Inner> && !icom::idl::Variable<t::Inner>);
static_assert(icom::idl::Enum<t::Color>);
static_assert(Traits<t::Sample>::name == "t::Sample" && Traits<t::Sample>::ros2_name.empty());
static_assert(Traits<t::Inner>::name == "t::Inner");
static_assert(icom::idl::EnumTraits<t::Color>::name == "t::Color");
static_assert(icom::idl::EnumTraits<t::Color>::values.size() == 3);
static_assert(icom::idl::EnumTraits<t::Color>::values[2].name == "BLUE" &&
              icom::idl::EnumTraits<t::Color>::values[2].value == 2);
static_assert(static_cast<std::uint32_t>(t::Color::BLUE) == 2);
static_assert(t::Sample{} == t::Sample{} && t::Inner{1, 2.0} != t::Inner{1, 3.0});

// fields() names every member in order, with the bounds (a constexpr visitor).
struct FieldLog {
  std::array<icom::idl::Field, 64> fields{};
  std::size_t count = 0;
  template <class M>
  constexpr void operator()(icom::idl::Field f, M&) {
    fields[count++] = f;
  }
};
template <class T>
constexpr FieldLog fields_of() {
  FieldLog log;
  T value{};
  Traits<T>::fields(log, value);
  return log;
}
constexpr FieldLog sample_fields = fields_of<t::Sample>();
static_assert(sample_fields.count == 11);
static_assert(sample_fields.fields[0].name == "o" && sample_fields.fields[10].name == "last");
static_assert(sample_fields.fields[8].name == "bs" && sample_fields.fields[8].string_bound == 8 &&
              sample_fields.fields[8].sequence_bound == 0);
static_assert(sample_fields.fields[9].name == "inners" && sample_fields.fields[9].sequence_bound == 2);
static_assert(sample_fields.fields[3].name == "v" && sample_fields.fields[3].sequence_bound == 0);

// ---- the generator's other features (idl/gen_test/msg/Features.idl) --------------------------
using gen_test::msg::Features;
static_assert(same<decltype(Features::b), bool> && same<decltype(Features::c), char>);
static_assert(same<decltype(Features::o), std::uint8_t> && same<decltype(Features::i8), std::int8_t>);
static_assert(same<decltype(Features::s), std::int16_t> && same<decltype(Features::us), std::uint16_t>);
static_assert(same<decltype(Features::l), std::int32_t> && same<decltype(Features::ul), std::uint32_t>);
static_assert(same<decltype(Features::ll), std::int64_t> && same<decltype(Features::ull), std::uint64_t>);
static_assert(same<decltype(Features::i64), std::int64_t> && same<decltype(Features::u64), std::uint64_t>);
static_assert(same<decltype(Features::f), float> && same<decltype(Features::d), double>);
static_assert(same<decltype(Features::name), std::string>);                // typedef string<16>
static_assert(same<decltype(Features::names), std::vector<std::string>>);  // typedef sequence<Name, 4>
static_assert(same<decltype(Features::row), std::array<double, 3>>);       // typedef double Row[3]
static_assert(same<decltype(Features::matrix), std::array<std::array<double, 3>, 2>>);  // Row matrix[2]
static_assert(same<decltype(Features::grid), std::array<std::array<std::uint8_t, 3>, 2>>);
static_assert(same<decltype(Features::words), std::vector<std::string>>);
static_assert(same<decltype(Features::header), std_msgs::msg::Header>);
static_assert(same<decltype(Features::level), gen_test::msg::Level>);
static_assert(same<gen_test::msg::Row, std::array<double, 3>>);
constexpr FieldLog feature_fields = fields_of<gen_test::msg::Features>();
constexpr icom::idl::Field field_named(const FieldLog& log, std::string_view name) {
  for (std::size_t i = 0; i < log.count; i++)
    if (log.fields[i].name == name) return log.fields[i];
  return {};
}
static_assert(field_named(feature_fields, "name").string_bound == 16);
static_assert(field_named(feature_fields, "names").sequence_bound == 4 &&
              field_named(feature_fields, "names").string_bound == 16);
static_assert(field_named(feature_fields, "bounded").sequence_bound == 5);
static_assert(field_named(feature_fields, "words").string_bound == 8 &&
              field_named(feature_fields, "words").sequence_bound == 0);
static_assert(field_named(feature_fields, "id").name == "id");  // @key: kept, ignored
static_assert(Traits<Features>::ros2_name == "gen_test::msg::dds_::Features_");
static_assert(Traits<gen_test::deep::er::Fixed>::name == "gen_test::deep::er::Fixed");
static_assert(Traits<gen_test::deep::er::Fixed>::ros2_name.empty());  // not pkg::msg
static_assert(std::is_trivially_copyable_v<gen_test::deep::er::Fixed>);
static_assert(same<decltype(gen_test::msg::User::features), std::vector<Features>>);
// constants: in their namespace, and rosidl's Features_Constants also as members
static_assert(gen_test::msg::ANSWER == -42 && same<decltype(gen_test::msg::ANSWER), const std::int32_t>);
static_assert(gen_test::msg::PI == 3.25);
static_assert(gen_test::msg::GREETING == "hi \"there\"");
static_assert(gen_test::msg::ENABLED);
static_assert(gen_test::msg::Features_Constants::LIMIT == 500 && Features::LIMIT == 500);
static_assert(Features::BIG == -9000000000LL && same<decltype(Features::BIG), const std::int64_t>);
static_assert(static_cast<std::uint32_t>(gen_test::msg::Level::HIGH) == 10);
static_assert(icom::idl::EnumTraits<gen_test::msg::Level>::values[1].value == 10);
// defaults: @default(value=...), and an enum's first enumerator when it is not 0
static_assert(Features{}.seven == 7 && Features{}.half == 0.5F && Features{}.yes && Features{}.i32 == 0);
static_assert(gen_test::msg::WithOdd{}.odd == gen_test::msg::Odd::FIVE);
static_assert(gen_test::msg::WithOdd{}.odds[1] == gen_test::msg::Odd::FIVE);
static_assert(gen_test::msg::WithOdd{}.grid[1][2] == gen_test::msg::Odd::FIVE);
static_assert(same<decltype(gen_test::msg::WithOdd::grid), std::array<std::array<gen_test::msg::Odd, 3>, 2>>);

// ---- the shipped ROS 2 types -------------------------------------------------------------------
static_assert(sensor_msgs::msg::PointField::FLOAT32 == 7);
static_assert(sensor_msgs::msg::PointField_Constants::FLOAT64 == 8);
static_assert(geometry_msgs::msg::Quaternion{}.w == 1.0 && geometry_msgs::msg::Quaternion{}.x == 0.0);
static_assert(Traits<geometry_msgs::msg::PoseStamped>::name == "geometry_msgs::msg::PoseStamped");
static_assert(Traits<geometry_msgs::msg::PoseStamped>::ros2_name == "geometry_msgs::msg::dds_::PoseStamped_");
static_assert(Traits<example_interfaces::srv::AddTwoInts_Request>::ros2_name ==
              "example_interfaces::srv::dds_::AddTwoInts_Request_");
static_assert(same<decltype(sensor_msgs::msg::CameraInfo::k), std::array<double, 9>>);
static_assert(same<decltype(sensor_msgs::msg::CameraInfo::d), std::vector<double>>);
static_assert(
    same<decltype(sensor_msgs::msg::PointCloud2::fields), std::vector<sensor_msgs::msg::PointField>>);
static_assert(same<decltype(geometry_msgs::msg::PoseWithCovariance::covariance), std::array<double, 36>>);
static_assert(same<decltype(stereo_msgs::msg::DisparityImage::t), float>);

template <class... T>
constexpr bool all_fixed = (std::is_trivially_copyable_v<T> && ...) && (!icom::idl::Variable<T> && ...);
template <class... T>
constexpr bool all_variable = (icom::idl::Variable<T> && ...);
static_assert(all_fixed<builtin_interfaces::msg::Time, geometry_msgs::msg::Point, geometry_msgs::msg::Vector3,
                        geometry_msgs::msg::Quaternion, geometry_msgs::msg::Pose, geometry_msgs::msg::Twist,
                        geometry_msgs::msg::Transform, geometry_msgs::msg::PoseWithCovariance,
                        geometry_msgs::msg::TwistWithCovariance, sensor_msgs::msg::RegionOfInterest,
                        example_interfaces::srv::AddTwoInts_Request,
                        example_interfaces::srv::AddTwoInts_Response, std_srvs::srv::SetBool_Request>);
static_assert(all_variable<std_msgs::msg::Header, std_msgs::msg::String, geometry_msgs::msg::PoseStamped,
                           geometry_msgs::msg::TwistStamped, geometry_msgs::msg::TransformStamped,
                           nav_msgs::msg::Odometry, sensor_msgs::msg::Image, sensor_msgs::msg::CameraInfo,
                           sensor_msgs::msg::Imu, sensor_msgs::msg::PointField, sensor_msgs::msg::PointCloud2,
                           stereo_msgs::msg::DisparityImage, std_srvs::srv::SetBool_Response>);
// all-double types are laid out as their CDR (research §5)
static_assert(sizeof(geometry_msgs::msg::Pose) == 7 * sizeof(double));
}  // namespace
