// libFuzzer target for the CDR readers of generated types: every byte string, read as the body
// of a registered type, must be either decoded into a value that writes back and reads back
// the same, or refused; never a crash, an out-of-bounds read, undefined behaviour or an
// allocation the bytes do not justify. Where the C++ type is known, the static codec
// (cdr_read<T>) must give the same verdict as the dynamic one (same error, offset and member),
// and write the same bytes for what it accepted.
//
// The input's first byte picks the type (modulo the number of types): 0 t::Sample, 1 t::Inner,
// 2 t::Wide, 3 pkg::msg::Point, then the shipped ROS 2 types (as known_types() lists them), then
// every other registered type (by name); the rest is the body. Built with clang
// (-fsanitize=fuzzer,address,undefined) as idl_fuzz_cdr when clang is
// installed; run: build/tests/idl/fuzz/idl_fuzz_cdr tests/idl/fuzz/corpus -max_total_time=60
// The same entry point runs in the normal test suite over the corpus (fuzz_corpus_test.cpp).
// Seeds: tests/idl/fuzz/make_corpus.py.

#include <cstddef>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <span>
#include <vector>

#include "handwritten_sample.hpp"
#include "test_types.hpp"
#include "test_values.hpp"
// The shipped ROS 2 types (icom::messages, generated from icom/msg): fuzzed with both codecs.
#include <builtin_interfaces/msg/Time.hpp>
#include <example_interfaces/srv/AddTwoInts.hpp>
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


namespace {

namespace idl = icom::idl;

using StaticCheck = void (*)(std::span<const std::byte> in, const idl::CdrStatus& dynamic,
                             const std::vector<std::byte>& dynamic_written);

struct Target {
  std::shared_ptr<const idl::TypeInfo> type;
  StaticCheck check_static = nullptr;  // null: only the registry knows the type
};

template <class T>
void check_static(std::span<const std::byte> in, const idl::CdrStatus& dynamic,
                  const std::vector<std::byte>& dynamic_written) {
  T object{};
  const idl::CdrStatus status = idl::cdr_read(in, object);
  if (status.error != dynamic.error || status.offset != dynamic.offset || status.path != dynamic.path) {
    std::fprintf(stderr, "%s: static codec: error %d at %zu '%s', dynamic codec: error %d at %zu '%s'\n",
                 std::string(idl::Traits<T>::name).c_str(), static_cast<int>(status.error), status.offset,
                 status.path.c_str(), static_cast<int>(dynamic.error), dynamic.offset, dynamic.path.c_str());
    std::abort();
  }
  if (!status) return;
  std::vector<std::byte> written(idl::cdr_size(object));
  std::size_t size = 0;
  if (!idl::cdr_write(object, written, size) || size != written.size()) std::abort();
  if (written != dynamic_written) std::abort();
}

template <class T>
Target known() {
  return Target{idl::describe<T>(), &check_static<T>};
}

std::vector<Target> known_types() {
  return {known<t::Sample>(),
          known<t::Inner>(),
          known<t::Wide>(),
          known<pkg::msg::Point>(),
          known<builtin_interfaces::msg::Time>(),
          known<std_msgs::msg::Header>(),
          known<std_msgs::msg::String>(),
          known<geometry_msgs::msg::Point>(),
          known<geometry_msgs::msg::Vector3>(),
          known<geometry_msgs::msg::Quaternion>(),
          known<geometry_msgs::msg::Pose>(),
          known<geometry_msgs::msg::PoseStamped>(),
          known<geometry_msgs::msg::Twist>(),
          known<geometry_msgs::msg::TwistStamped>(),
          known<geometry_msgs::msg::Transform>(),
          known<geometry_msgs::msg::TransformStamped>(),
          known<geometry_msgs::msg::PoseWithCovariance>(),
          known<geometry_msgs::msg::TwistWithCovariance>(),
          known<sensor_msgs::msg::Image>(),
          known<sensor_msgs::msg::CameraInfo>(),
          known<sensor_msgs::msg::RegionOfInterest>(),
          known<sensor_msgs::msg::Imu>(),
          known<sensor_msgs::msg::PointField>(),
          known<sensor_msgs::msg::PointCloud2>(),
          known<stereo_msgs::msg::DisparityImage>(),
          known<nav_msgs::msg::Odometry>(),
          known<example_interfaces::srv::AddTwoInts_Request>(),
          known<example_interfaces::srv::AddTwoInts_Response>(),
          known<std_srvs::srv::SetBool_Request>(),
          known<std_srvs::srv::SetBool_Response>()};
}

const std::vector<Target>& targets() {
  static const std::vector<Target> list = [] {
    std::vector<Target> all = known_types();
    for (const auto& type : idl::registered_types()) {
      bool listed = false;
      for (const auto& target : all)
        listed = listed || (target.type->name == type->name && target.type->hash == type->hash);
      if (!listed) all.push_back(Target{type, nullptr});
    }
    return all;
  }();
  return list;
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  if (size == 0) return 0;
  const auto& list = targets();
  const Target& target = list[data[0] % list.size()];
  const std::span<const std::byte> body(reinterpret_cast<const std::byte*>(data) + 1, size - 1);

  idl::Value value;
  const idl::CdrStatus status = idl::dynamic_read(*target.type, body, value);
  std::vector<std::byte> written;
  if (status) {
    // Accepted: the value writes (every value read is writable), and reads back the same.
    if (!idl::dynamic_write(*target.type, value, written)) std::abort();
    if (written.size() > body.size()) std::abort();
    idl::Value again;
    if (!idl::dynamic_read(*target.type, written, again)) std::abort();
    if (!idl_test::same(value, again)) std::abort();
  } else if (status.offset > body.size() || status.error == idl::CdrError::ok) {
    std::abort();
  }
  if (target.check_static != nullptr) target.check_static(body, status, written);
  return 0;
}
