// icom's side of the ROS 2 interop test of generated types (ros2_typed_interop_test.py):
// a `ros2 = true` DDS endpoint of std_msgs/String or geometry_msgs/PoseStamped
// (tests/dds/ros2_test_types.hpp), opened as typed endpoints of generated types open theirs.
//   ros2_typed_peer pub|sub domain=N system=S topic=T type=string|pose [seconds=S]
// Both first print `body I HEX` for each of the agreed values (below; the Python side has
// the same ones): icom's CDR body of value I. pub then publishes the values in turn every
// 20 ms until `seconds` pass; sub prints `got I HEX` for every received message (I: the value
// it equals, `?` when none; HEX: the body as received) and exits once it got every value.

#include <cstdio>
#include <map>
#include <string>
#include <thread>
#include <vector>

#include "dds/transport.hpp"
#include "ros2_test_types.hpp"

namespace {

using namespace std::chrono_literals;
using icom::internal::Lane;
using icom::internal::Role;

std::vector<std_msgs::msg::String> strings() {
  return {{"hello ROS 2"}, {""}, {"caf\xc3\xa9 \xe2\x9c\x93"}, {std::string(300, 'z')}};
}

std::vector<geometry_msgs::msg::PoseStamped> poses() {
  geometry_msgs::msg::PoseStamped a;
  a.header.stamp = {1700000000, 123456789};
  a.header.frame_id = "map";
  a.pose.position = {1.5, -2.25, 3.0};
  a.pose.orientation = {0.0, 0.0, 0.7071067811865476, 0.7071067811865476};
  geometry_msgs::msg::PoseStamped b;
  b.header.stamp = {-1, 0};
  b.header.frame_id = "";
  b.pose.position = {0.0, 0.0, 0.0};
  b.pose.orientation = {0.0, 0.0, 0.0, 1.0};
  geometry_msgs::msg::PoseStamped c;
  c.header.stamp = {7, 999999999};
  c.header.frame_id = "base_link_with_odd_len";
  c.pose.position = {-1e-9, 1e300, 42.0};
  c.pose.orientation = {0.5, -0.5, 0.5, -0.5};
  return {a, b, c};
}

std::string hex(const std::byte* data, std::size_t size) {
  std::string text;
  char two[3];
  for (std::size_t i = 0; i < size; ++i) {
    std::snprintf(two, sizeof two, "%02x", std::to_integer<unsigned>(data[i]));
    text += two;
  }
  return text.empty() ? "-" : text;
}

void say(const std::string& line) {
  std::printf("%s\n", line.c_str());
  std::fflush(stdout);
}

template <class T>
int run(const std::string& mode, const std::shared_ptr<icom::internal::DdsParticipant>& participant,
        const icom::TopicOptions& options, const std::vector<T>& values, int seconds) {
  icom::internal::TopicSpec spec;
  spec.identity = std::string(icom::idl::Traits<T>::name);
  spec.message_size[0] = 4096;
  spec.ops[0] = &ros2_test::ops_of<T>();
  std::vector<std::vector<std::byte>> bodies;
  for (std::size_t i = 0; i < values.size(); ++i) {
    bodies.push_back(ros2_test::body_of(values[i]));
    say("body " + std::to_string(i) + " " + hex(bodies[i].data(), bodies[i].size()));
  }
  const auto end = std::chrono::steady_clock::now() + std::chrono::seconds(seconds);
  if (mode == "pub") {
    auto writer =
        icom::internal::DdsTransport::open(participant, options, icom::Pattern::pub_sub, Role::writer, spec);
    for (std::size_t n = 0; std::chrono::steady_clock::now() < end; ++n) {
      const auto& body = bodies[n % bodies.size()];
      auto slot = writer->loan(Lane::primary, body.size());
      if (!slot) return 1;
      std::memcpy(slot->data, body.data(), body.size());
      slot->size = body.size();
      if (!writer->publish(*slot)) return 1;
      std::this_thread::sleep_for(20ms);
    }
    return 0;
  }
  auto reader = icom::internal::DdsTransport::open(participant, options, icom::Pattern::pub_sub,
                                                   Role::subscriber, spec);
  std::map<std::size_t, bool> seen;
  while (seen.size() < values.size() && std::chrono::steady_clock::now() < end) {
    auto slot = reader->receive(Lane::primary, 0, icom::internal::Clock::now() + 200ms);
    if (!slot) continue;
    T value{};
    std::string index = "?";
    if (ros2_test::read_body(std::span<const std::byte>(slot->data, slot->size), value)) {
      for (std::size_t i = 0; i < values.size(); ++i)
        if (values[i] == value) {
          index = std::to_string(i);
          seen[i] = true;
        }
    }
    say("got " + index + " " + hex(slot->data, slot->size));
    reader->release(*slot);
  }
  say("dropped " + std::to_string(reader->statistics().dropped));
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
    auto participant = icom::internal::DdsParticipant::create(args.at("system"), settings);
    icom::TopicOptions options;
    options.name = args.at("topic");
    options.transport = icom::Transport::dds;
    options.ros2 = true;
    options.pattern = icom::Pattern::pub_sub;
    options.policy = icom::Policy::block;
    options.depth = 16;
    options.block_timeout = 5s;
    const int seconds = args.count("seconds") != 0 ? std::stoi(args["seconds"]) : 30;
    if (args.at("type") == "string") return run(mode, participant, options, strings(), seconds);
    if (args.at("type") == "pose") return run(mode, participant, options, poses(), seconds);
    std::fprintf(stderr, "ros2_typed_peer: unknown type '%s'\n", args["type"].c_str());
    return 2;
  } catch (const std::exception& error) {
    std::fprintf(stderr, "ros2_typed_peer: %s\n", error.what());
    return 1;
  }
}
