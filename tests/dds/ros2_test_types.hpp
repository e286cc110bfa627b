#pragma once
// ROS 2 message types in the shape the IDL generator writes (icom/idl/traits.hpp,
// tests/idl/handwritten_sample.hpp), by hand, for the tests of `ros2 = true` with generated
// types (ros2_typed_format.cpp): std_msgs/String, std_msgs/Header, builtin_interfaces/Time,
// geometry_msgs/{Point, Quaternion, Pose, PoseStamped, Point32, Polygon} as in ROS 2 humble.
//
// Until the static codec of idl/cdr.hpp lands (issue 16, another branch), their TypeOps
// (ops_of<T>()) come from a small XCDR1 codec written here for these types only, with the
// checks cdr.hpp promises (lengths and counts against the bytes left, NUL, paths). With the
// codec: ops_of<T>() becomes icom::internal::type_ops<T>(), and these types get their
// ICOM_IDL_REGISTER lines.

#include <array>
#include <cstdint>
#include <cstring>
#include <memory>
#include <span>
#include <string>
#include <type_traits>
#include <vector>

#include <icom/internal/type_ops.hpp>

namespace builtin_interfaces::msg {
struct Time {
  std::int32_t sec{};
  std::uint32_t nanosec{};
  friend bool operator==(const Time&, const Time&) = default;
};
}  // namespace builtin_interfaces::msg
namespace std_msgs::msg {
struct Header {
  ::builtin_interfaces::msg::Time stamp{};
  std::string frame_id{};
  friend bool operator==(const Header&, const Header&) = default;
};
struct String {
  std::string data{};
  friend bool operator==(const String&, const String&) = default;
};
}  // namespace std_msgs::msg
namespace geometry_msgs::msg {
struct Point {
  double x{};
  double y{};
  double z{};
  friend bool operator==(const Point&, const Point&) = default;
};
struct Quaternion {
  double x{};
  double y{};
  double z{};
  double w{1.0};
  friend bool operator==(const Quaternion&, const Quaternion&) = default;
};
struct Pose {
  ::geometry_msgs::msg::Point position{};
  ::geometry_msgs::msg::Quaternion orientation{};
  friend bool operator==(const Pose&, const Pose&) = default;
};
struct PoseStamped {
  ::std_msgs::msg::Header header{};
  ::geometry_msgs::msg::Pose pose{};
  friend bool operator==(const PoseStamped&, const PoseStamped&) = default;
};
struct Point32 {
  float x{};
  float y{};
  float z{};
  friend bool operator==(const Point32&, const Point32&) = default;
};
struct Polygon {
  std::vector<::geometry_msgs::msg::Point32> points{};
  friend bool operator==(const Polygon&, const Polygon&) = default;
};
}  // namespace geometry_msgs::msg

#define ROS2_TEST_TRAITS(Type, Name, Ros2, ...)                 \
  template <>                                                   \
  struct icom::idl::Traits<Type> {                              \
    static constexpr std::string_view name = Name;              \
    static constexpr std::string_view ros2_name = Ros2;         \
    template <class Visitor, class Self>                        \
    static constexpr void fields(Visitor&& visit, Self& self) { \
      __VA_ARGS__                                               \
    }                                                           \
  };
ROS2_TEST_TRAITS(::builtin_interfaces::msg::Time, "builtin_interfaces::msg::Time",
                 "builtin_interfaces::msg::dds_::Time_", visit(::icom::idl::Field{"sec"}, self.sec);
                 visit(::icom::idl::Field{"nanosec"}, self.nanosec);)
ROS2_TEST_TRAITS(::std_msgs::msg::Header, "std_msgs::msg::Header", "std_msgs::msg::dds_::Header_",
                 visit(::icom::idl::Field{"stamp"}, self.stamp);
                 visit(::icom::idl::Field{"frame_id"}, self.frame_id);)
ROS2_TEST_TRAITS(::std_msgs::msg::String, "std_msgs::msg::String", "std_msgs::msg::dds_::String_",
                 visit(::icom::idl::Field{"data"}, self.data);)
ROS2_TEST_TRAITS(::geometry_msgs::msg::Point, "geometry_msgs::msg::Point", "geometry_msgs::msg::dds_::Point_",
                 visit(::icom::idl::Field{"x"}, self.x);
                 visit(::icom::idl::Field{"y"}, self.y); visit(::icom::idl::Field{"z"}, self.z);)
ROS2_TEST_TRAITS(::geometry_msgs::msg::Quaternion, "geometry_msgs::msg::Quaternion",
                 "geometry_msgs::msg::dds_::Quaternion_", visit(::icom::idl::Field{"x"}, self.x);
                 visit(::icom::idl::Field{"y"}, self.y); visit(::icom::idl::Field{"z"}, self.z);
                 visit(::icom::idl::Field{"w"}, self.w);)
ROS2_TEST_TRAITS(::geometry_msgs::msg::Pose, "geometry_msgs::msg::Pose", "geometry_msgs::msg::dds_::Pose_",
                 visit(::icom::idl::Field{"position"}, self.position);
                 visit(::icom::idl::Field{"orientation"}, self.orientation);)
ROS2_TEST_TRAITS(::geometry_msgs::msg::PoseStamped, "geometry_msgs::msg::PoseStamped",
                 "geometry_msgs::msg::dds_::PoseStamped_", visit(::icom::idl::Field{"header"}, self.header);
                 visit(::icom::idl::Field{"pose"}, self.pose);)
ROS2_TEST_TRAITS(::geometry_msgs::msg::Point32, "geometry_msgs::msg::Point32",
                 "geometry_msgs::msg::dds_::Point32_", visit(::icom::idl::Field{"x"}, self.x);
                 visit(::icom::idl::Field{"y"}, self.y); visit(::icom::idl::Field{"z"}, self.z);)
ROS2_TEST_TRAITS(::geometry_msgs::msg::Polygon, "geometry_msgs::msg::Polygon",
                 "geometry_msgs::msg::dds_::Polygon_", visit(::icom::idl::Field{"points"}, self.points);)
#undef ROS2_TEST_TRAITS

namespace ros2_test {

// ---- the test codec (XCDR1 body, little-endian host; alignment relative to the body) ----

class CdrOut {
 public:
  std::vector<std::byte> bytes;
  template <class V>
  void put(V value) {
    align(sizeof(V));
    const auto at = bytes.size();
    bytes.resize(at + sizeof(V));
    std::memcpy(bytes.data() + at, &value, sizeof(V));
  }
  void put_string(const std::string& text) {
    put(static_cast<std::uint32_t>(text.size() + 1));
    for (const char c : text) bytes.push_back(static_cast<std::byte>(c));
    bytes.push_back(std::byte{0});
  }

 private:
  void align(std::size_t n) {
    n = n > 8 ? 8 : n;
    while (bytes.size() % n != 0) bytes.push_back(std::byte{0});
  }
};

class CdrIn {
 public:
  explicit CdrIn(std::span<const std::byte> in) : in_(in) {}
  icom::idl::CdrStatus status;
  template <class V>
  bool get(V& value, const char* path) {
    if (!status) return false;
    const std::size_t at = (at_ + sizeof(V) - 1) / sizeof(V) * sizeof(V);  // V: at most 8 bytes
    if (at > in_.size() || in_.size() - at < sizeof(V)) return fail(icom::idl::CdrError::truncated, path);
    std::memcpy(&value, in_.data() + at, sizeof(V));
    at_ = at + sizeof(V);
    return true;
  }
  bool get_string(std::string& text, const char* path) {
    std::uint32_t length = 0;
    if (!get(length, path)) return false;
    if (length == 0) return fail(icom::idl::CdrError::bad_string, path);
    if (length > in_.size() - at_) return fail(icom::idl::CdrError::truncated, path);
    if (in_[at_ + length - 1] != std::byte{0}) return fail(icom::idl::CdrError::bad_string, path);
    text.assign(reinterpret_cast<const char*>(in_.data() + at_), length - 1);
    at_ += length;
    return true;
  }
  // A count of elements of at least `min_size` bytes each, checked against the bytes left.
  bool get_count(std::uint32_t& count, std::size_t min_size, const char* path) {
    if (!get(count, path)) return false;
    if (std::uint64_t{count} * min_size > in_.size() - at_) return fail(icom::idl::CdrError::truncated, path);
    return true;
  }

 private:
  bool fail(icom::idl::CdrError error, const char* path) {
    status = {error, at_, path};
    return false;
  }
  std::span<const std::byte> in_;
  std::size_t at_ = 0;
};

inline void write(CdrOut& out, const builtin_interfaces::msg::Time& v) {
  out.put(v.sec);
  out.put(v.nanosec);
}
inline void write(CdrOut& out, const std_msgs::msg::Header& v) {
  write(out, v.stamp);
  out.put_string(v.frame_id);
}
inline void write(CdrOut& out, const std_msgs::msg::String& v) {
  out.put_string(v.data);
}
inline void write(CdrOut& out, const geometry_msgs::msg::Point& v) {
  out.put(v.x);
  out.put(v.y);
  out.put(v.z);
}
inline void write(CdrOut& out, const geometry_msgs::msg::PoseStamped& v) {
  write(out, v.header);
  write(out, v.pose.position);
  const auto& q = v.pose.orientation;
  out.put(q.x);
  out.put(q.y);
  out.put(q.z);
  out.put(q.w);
}
inline void write(CdrOut& out, const geometry_msgs::msg::Polygon& v) {
  out.put(static_cast<std::uint32_t>(v.points.size()));
  for (const auto& p : v.points) {
    out.put(p.x);
    out.put(p.y);
    out.put(p.z);
  }
}

inline bool read(CdrIn& in, std_msgs::msg::String& v) {
  return in.get_string(v.data, "data");
}
inline bool read(CdrIn& in, geometry_msgs::msg::Point& v) {
  return in.get(v.x, "x") && in.get(v.y, "y") && in.get(v.z, "z");
}
inline bool read(CdrIn& in, geometry_msgs::msg::PoseStamped& v) {
  auto& p = v.pose.position;
  auto& q = v.pose.orientation;
  return in.get(v.header.stamp.sec, "header.stamp.sec") &&
         in.get(v.header.stamp.nanosec, "header.stamp.nanosec") &&
         in.get_string(v.header.frame_id, "header.frame_id") && in.get(p.x, "pose.position.x") &&
         in.get(p.y, "pose.position.y") && in.get(p.z, "pose.position.z") &&
         in.get(q.x, "pose.orientation.x") && in.get(q.y, "pose.orientation.y") &&
         in.get(q.z, "pose.orientation.z") && in.get(q.w, "pose.orientation.w");
}
inline bool read(CdrIn& in, geometry_msgs::msg::Polygon& v) {
  std::uint32_t count = 0;
  if (!in.get_count(count, 12, "points")) return false;
  v.points.resize(count);
  for (auto& p : v.points)
    if (!in.get(p.x, "points.x") || !in.get(p.y, "points.y") || !in.get(p.z, "points.z")) return false;
  return true;
}

template <class T>
std::vector<std::byte> body_of(const T& value) {
  CdrOut out;
  write(out, value);
  return std::move(out.bytes);
}

template <class T>
icom::idl::CdrStatus read_body(std::span<const std::byte> body, T& value) {
  CdrIn in(body);
  read(in, value);
  return in.status;
}

// TypeOps of T over the test codec (the shape of icom::internal::type_ops<T>()).
template <class T>
const icom::internal::TypeOps& ops_of() noexcept {
  static const icom::internal::TypeOps ops{
      [] {
        static const auto info = [] {
          auto made = std::make_shared<icom::idl::TypeInfo>();
          made->name = std::string(icom::idl::Traits<T>::name);
          made->ros2_name = std::string(icom::idl::Traits<T>::ros2_name);
          made->fixed_size = std::is_trivially_copyable_v<T>;
          return std::shared_ptr<const icom::idl::TypeInfo>(made);
        }();
        return info;
      },
      std::is_trivially_copyable_v<T>,
      sizeof(T),
      alignof(T),
      [](const void* object) noexcept { return body_of(*static_cast<const T*>(object)).size(); },
      [](const void* object, std::span<std::byte> out, std::size_t& written) noexcept {
        const auto body = body_of(*static_cast<const T*>(object));
        if (body.size() > out.size()) return icom::idl::CdrStatus{icom::idl::CdrError::too_large, 0, {}};
        std::memcpy(out.data(), body.data(), body.size());
        written = body.size();
        return icom::idl::CdrStatus{};
      },
      [](std::span<const std::byte> in, void* object) { return read_body(in, *static_cast<T*>(object)); },
      [](std::span<const std::byte> in) noexcept {
        try {
          T scratch{};
          return read_body(in, scratch);
        } catch (...) {
          return icom::idl::CdrStatus{icom::idl::CdrError::too_large, 0, {}};
        }
      },
      [](void* object) noexcept { static_cast<T*>(object)->~T(); },
  };
  return ops;
}

// A type without a ROS 2 name (a struct outside `<package>::msg`), for the refusal.
struct Plain {
  std::string text{};
};
inline void write(CdrOut& out, const Plain& v) {
  out.put_string(v.text);
}
inline bool read(CdrIn& in, Plain& v) {
  return in.get_string(v.text, "text");
}

}  // namespace ros2_test

template <>
struct icom::idl::Traits<::ros2_test::Plain> {
  static constexpr std::string_view name = "ros2_test::Plain";
  static constexpr std::string_view ros2_name = "";
  template <class Visitor, class Self>
  static constexpr void fields(Visitor&& visit, Self& self) {
    visit(::icom::idl::Field{"text"}, self.text);
  }
};
