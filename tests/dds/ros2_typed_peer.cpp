// icom's side of the ROS 2 interop test of generated types (ros2_typed_interop_test.py):
// a `ros2 = true` typed endpoint of std_msgs/String or geometry_msgs/PoseStamped (the shipped
// generated types, icom::messages).
//   ros2_typed_peer pub|sub domain=N system=S topic=T type=string|pose [seconds=S]
// Both first print `body I HEX` for each of the agreed values (below; the Python side has
// the same ones): icom's CDR body of value I (idl::cdr_write). pub then publishes the values
// in turn every 20 ms until `seconds` pass; sub prints `got I HEX` for every received message
// (I: the value it equals, `?` when none; HEX: the body as received, Sample::serialized()),
// then `dropped N`, and exits once it got every value.

#include <cstdio>
#include <geometry_msgs/msg/PoseStamped.hpp>
#include <map>
#include <std_msgs/msg/String.hpp>
#include <string>
#include <thread>
#include <vector>

#include <icom/icom.hpp>

namespace {

using namespace std::chrono_literals;

std::vector<std_msgs::msg::String> strings() {
  return {{"hello ROS 2"}, {""}, {"caf\xc3\xa9 \xe2\x9c\x93"}, {std::string(300, 'z')}};
}

geometry_msgs::msg::PoseStamped pose(std::int32_t sec, std::uint32_t nanosec, const std::string& frame,
                                     std::array<double, 3> p, std::array<double, 4> q) {
  geometry_msgs::msg::PoseStamped value;
  value.header.stamp.sec = sec;
  value.header.stamp.nanosec = nanosec;
  value.header.frame_id = frame;
  value.pose.position.x = p[0];
  value.pose.position.y = p[1];
  value.pose.position.z = p[2];
  value.pose.orientation.x = q[0];
  value.pose.orientation.y = q[1];
  value.pose.orientation.z = q[2];
  value.pose.orientation.w = q[3];
  return value;
}

std::vector<geometry_msgs::msg::PoseStamped> poses() {
  return {pose(1700000000, 123456789, "map", {1.5, -2.25, 3.0},
               {0.0, 0.0, 0.7071067811865476, 0.7071067811865476}),
          pose(-1, 0, "", {0.0, 0.0, 0.0}, {0.0, 0.0, 0.0, 1.0}),
          pose(7, 999999999, "base_link_with_odd_len", {-1e-9, 1e300, 42.0}, {0.5, -0.5, 0.5, -0.5})};
}

std::string hex(std::span<const std::byte> bytes) {
  std::string text;
  char two[3];
  for (const std::byte b : bytes) {
    std::snprintf(two, sizeof two, "%02x", std::to_integer<unsigned>(b));
    text += two;
  }
  return text.empty() ? "-" : text;
}

void say(const std::string& line) {
  std::printf("%s\n", line.c_str());
  std::fflush(stdout);
}

template <class T>
int run(const std::string& mode, icom::Domain& domain, const icom::TopicOptions& options,
        const std::vector<T>& values, int seconds) {
  for (std::size_t i = 0; i < values.size(); ++i) {
    std::vector<std::byte> body(icom::idl::cdr_size(values[i]));
    std::size_t written = 0;
    if (!icom::idl::cdr_write(values[i], body, written)) return 1;
    say("body " + std::to_string(i) + " " + hex({body.data(), written}));
  }
  const auto end = std::chrono::steady_clock::now() + std::chrono::seconds(seconds);
  if (mode == "pub") {
    auto pub = domain.publisher<T>(options);
    for (std::size_t n = 0; std::chrono::steady_clock::now() < end; ++n) {
      if (!pub.publish(values[n % values.size()])) return 1;
      std::this_thread::sleep_for(20ms);
    }
    return 0;
  }
  auto sub = domain.subscriber<T>(options);
  std::map<std::size_t, bool> seen;
  while (seen.size() < values.size() && std::chrono::steady_clock::now() < end) {
    auto sample = sub.receive(200ms);
    if (!sample) continue;
    std::string index = "?";
    for (std::size_t i = 0; i < values.size(); ++i)
      if (values[i] == **sample) {
        index = std::to_string(i);
        seen[i] = true;
      }
    say("got " + index + " " + hex(sample->serialized()));
  }
  say("dropped " + std::to_string(sub.statistics().dropped));
  return seen.size() == values.size() ? 0 : 1;
}

}  // namespace

int main(int argc, char** argv) {
  if (argc < 2) {
    std::fprintf(stderr,
                 "usage: ros2_typed_peer pub|sub domain=N system=S topic=T type=string|pose [seconds=S]\n");
    return 2;
  }
  const std::string mode = argv[1];
  std::map<std::string, std::string> args;
  for (int i = 2; i < argc; ++i) {
    const std::string text = argv[i];
    const auto eq = text.find('=');
    if (eq != std::string::npos) args[text.substr(0, eq)] = text.substr(eq + 1);
  }
  try {
    icom::DdsSettings settings;
    settings.domain_id = std::stoi(args.at("domain"));
    icom::Domain domain(args.at("system"), icom::Transport::dds, settings);
    icom::TopicOptions options;
    options.name = args.at("topic");
    options.transport = icom::Transport::dds;
    options.ros2 = true;
    options.policy = icom::Policy::block;
    options.depth = 16;
    options.block_timeout = 5s;
    const int seconds = args.count("seconds") != 0 ? std::stoi(args["seconds"]) : 30;
    if (args.at("type") == "string") return run(mode, domain, options, strings(), seconds);
    if (args.at("type") == "pose") return run(mode, domain, options, poses(), seconds);
    std::fprintf(stderr, "ros2_typed_peer: unknown type '%s'\n", args["type"].c_str());
    return 2;
  } catch (const std::exception& error) {
    std::fprintf(stderr, "ros2_typed_peer: %s\n", error.what());
    return 1;
  }
}
