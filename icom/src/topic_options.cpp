#include "icom/topic_options.hpp"

#include <algorithm>
#include <array>
#include <cctype>
#include <charconv>
#include <cstdlib>
#include <utility>

#include "icom/error.hpp"
#include "icom/units.hpp"

namespace icom {
namespace {

template <class Enum, std::size_t N>
using Names = std::array<std::pair<std::string_view, Enum>, N>;

constexpr Names<Transport, 4> transport_names{{{"inproc", Transport::inproc},
                                               {"shm", Transport::shm},
                                               {"dds", Transport::dds},
                                               {"auto", Transport::automatic}}};
constexpr Names<Pattern, 3> pattern_names{
    {{"pub_sub", Pattern::pub_sub}, {"push_pull", Pattern::push_pull}, {"req_rep", Pattern::req_rep}}};
constexpr Names<Policy, 2> policy_names{{{"keep_latest", Policy::keep_latest}, {"block", Policy::block}}};
constexpr Names<Reliability, 2> reliability_names{
    {{"reliable", Reliability::reliable}, {"best_effort", Reliability::best_effort}}};
constexpr Names<Durability, 2> durability_names{
    {{"volatile", Durability::volatile_}, {"transient_local", Durability::transient_local}}};
constexpr Names<bool, 8> bool_names{{{"true", true},
                                     {"false", false},
                                     {"yes", true},
                                     {"no", false},
                                     {"on", true},
                                     {"off", false},
                                     {"1", true},
                                     {"0", false}}};
constexpr Names<WaitStrategy, 3> wait_names{{{"block", WaitStrategy::block},
                                             {"spin_then_block", WaitStrategy::spin_then_block},
                                             {"busy_poll", WaitStrategy::busy_poll}}};

std::string_view trim(std::string_view text) {
  while (!text.empty() && std::isspace(static_cast<unsigned char>(text.front()))) text.remove_prefix(1);
  while (!text.empty() && std::isspace(static_cast<unsigned char>(text.back()))) text.remove_suffix(1);
  return text;
}

template <class Enum, std::size_t N>
Enum parse_name(std::string_view text, const Names<Enum, N>& names, const char* what) {
  const std::string_view value = trim(text);
  std::string allowed;
  for (const auto& [name, item] : names) {
    if (name == value) return item;
    allowed += (allowed.empty() ? "" : ", ") + std::string(name);
  }
  throw Error("unknown " + std::string(what) + " '" + std::string(text) + "' (allowed: " + allowed + ")");
}

template <class Enum, std::size_t N>
std::string_view name_of(Enum value, const Names<Enum, N>& names) noexcept {
  for (const auto& [name, item] : names) {
    if (item == value) return name;
  }
  return "?";
}

std::uint32_t parse_count(std::string_view text, const char* key) {
  const std::string_view value = trim(text);
  std::uint32_t number = 0;
  const auto [end, error] = std::from_chars(value.data(), value.data() + value.size(), number);
  if (error == std::errc::result_out_of_range) {
    throw Error(std::string(key) + " '" + std::string(value) + "' is too large");
  }
  if (error != std::errc{} || end != value.data() + value.size()) {
    throw Error("bad " + std::string(key) + " '" + std::string(text) + "' (a whole number)");
  }
  return number;
}

}  // namespace

Transport parse_transport(std::string_view text) {
  return parse_name(text, transport_names, "transport");
}
Pattern parse_pattern(std::string_view text) {
  return parse_name(text, pattern_names, "pattern");
}
Policy parse_policy(std::string_view text) {
  return parse_name(text, policy_names, "policy");
}
WaitStrategy parse_wait_strategy(std::string_view text) {
  return parse_name(text, wait_names, "wait strategy");
}

Reliability parse_reliability(std::string_view text) {
  return parse_name(text, reliability_names, "reliability");
}
Durability parse_durability(std::string_view text) {
  return parse_name(text, durability_names, "durability");
}
bool parse_bool(std::string_view text) {
  return parse_name(text, bool_names, "boolean");
}
std::string_view to_string(Reliability value) noexcept {
  return name_of(value, reliability_names);
}
std::string_view to_string(Durability value) noexcept {
  return name_of(value, durability_names);
}

std::string_view to_string(Transport value) noexcept {
  return name_of(value, transport_names);
}
std::string_view to_string(Pattern value) noexcept {
  return name_of(value, pattern_names);
}
std::string_view to_string(Policy value) noexcept {
  return name_of(value, policy_names);
}
std::string_view to_string(WaitStrategy value) noexcept {
  return name_of(value, wait_names);
}

namespace {

void set_dds_type(TopicOptions& options, std::string_view value) {
  const auto type = trim(value);
  if (type == "sensor_msgs/Image" || type == "sensor_msgs/msg/Image")
    options.ros2 = true;
  else if (type == "icom" || type.empty())
    options.ros2 = false;
  else
    throw Error("unknown dds_type '" + std::string(value) + "' (allowed: icom, sensor_msgs/Image)");
}

// Every key of a [topic:NAME] section, in the order of the documentation.
const std::array<OptionKey<TopicOptions>, 16> topic_key_table{{
    {"transport", "inproc, shm, dds or auto (the Domain's choice)",
     [](TopicOptions& o, std::string_view v) { o.transport = parse_transport(v); }},
    {"depth", "queue length, 1 ... 1024",
     [](TopicOptions& o, std::string_view v) { o.depth = parse_count(v, "depth"); }},
    {"policy", "keep_latest or block: what a writer does when the queue is full",
     [](TopicOptions& o, std::string_view v) { o.policy = parse_policy(v); }},
    {"max_payload", "frame payload bytes (a size: 4MiB, 64KiB, 1.5MB)",
     [](TopicOptions& o, std::string_view v) { o.max_payload = parse_size(v); }},
    {"wait", "block, spin_then_block or busy_poll: how an endpoint waits",
     [](TopicOptions& o, std::string_view v) { o.wait = parse_wait_strategy(v); }},
    {"block_timeout", "how long a writer waits under policy = block (a duration)",
     [](TopicOptions& o, std::string_view v) { o.block_timeout = parse_duration(v); }},
    {"max_held", "slots beyond depth for loans and held samples, 1 ... 1024",
     [](TopicOptions& o, std::string_view v) { o.max_held = parse_count(v, "max_held"); }},
    {"max_endpoints", "endpoints attached at once, 2 ... 1024",
     [](TopicOptions& o, std::string_view v) { o.max_endpoints = parse_count(v, "max_endpoints"); }},
    {"timestamps", "true/false: stamp publish times and time receives (latency statistics)",
     [](TopicOptions& o, std::string_view v) { o.timestamps = parse_bool(v); }},
    {"reliability", "DDS: reliable or best_effort",
     [](TopicOptions& o, std::string_view v) { o.reliability = parse_reliability(v); }},
    {"durability", "DDS: volatile or transient_local",
     [](TopicOptions& o, std::string_view v) { o.durability = parse_durability(v); }},
    {"deadline", "DDS deadline period (a duration); 0 = none",
     [](TopicOptions& o, std::string_view v) { o.deadline = parse_duration(v); }},
    {"ros2", "DDS: true/false, the topic is rt/NAME for ROS 2 (frames: sensor_msgs/Image; generated types: their ROS 2 type; PUB-SUB)",
     [](TopicOptions& o, std::string_view v) { o.ros2 = parse_bool(v); }},
    {"ros2_frame_id", "DDS, ros2: the header frame_id of published images",
     [](TopicOptions& o, std::string_view v) { o.ros2_frame_id = std::string(trim(v)); }},
    {"dds_type", "DDS: icom or sensor_msgs/Image (the same as ros2 = true)", set_dds_type},
    {"bridge_dds", "true/false: PUB-SUB writers on inproc or shm also publish over DDS",
     [](TopicOptions& o, std::string_view v) { o.bridge_dds = parse_bool(v); }},
}};

template <class Target, std::size_t N>
std::string join_keys(const std::array<OptionKey<Target>, N>& table) {
  std::string keys;
  for (const auto& entry : table) keys += (keys.empty() ? "" : ", ") + std::string(entry.key);
  return keys;
}

template <class Target, std::size_t N>
const OptionKey<Target>* find_key(const std::array<OptionKey<Target>, N>& table, std::string_view key) {
  for (const auto& entry : table) {
    if (entry.key == key) return &entry;
  }
  return nullptr;
}

}  // namespace

std::span<const OptionKey<TopicOptions>> topic_keys() noexcept {
  return topic_key_table;
}

std::string_view option_keys() noexcept {
  static const std::string keys = join_keys(topic_key_table);
  return keys;
}

void set_option(TopicOptions& options, std::string_view key, std::string_view value) {
  try {
    const auto* entry = find_key(topic_key_table, key);
    if (entry == nullptr) throw Error("unknown key (allowed: " + std::string(option_keys()) + ")");
    entry->set(options, value);
  } catch (const Error& error) {
    throw Error("topic '" + options.name + "', key '" + std::string(key) + "': " + error.what());
  }
}

void TopicOptions::validate() const {
  auto fail = [&](const std::string& why) { throw Error("topic '" + name + "': " + why); };
  if (name.empty()) throw Error("a topic needs a name");
  if (name.size() > 200) fail("the name is longer than 200 characters");
  for (const char c : name) {
    if (static_cast<unsigned char>(c) < 0x20 || c == 0x7f) fail("the name contains a control character");
  }
  if (depth < 1 || depth > 1024) fail("depth " + std::to_string(depth) + " is outside 1 ... 1024");
  if (max_held < 1 || max_held > 1024)
    fail("max_held " + std::to_string(max_held) + " is outside 1 ... 1024");
  if (max_endpoints < 2 || max_endpoints > 1024)
    fail("max_endpoints " + std::to_string(max_endpoints) + " is outside 2 ... 1024");
  if (max_payload > (std::size_t{1} << 35)) fail("max_payload above 32 GiB");
  if (block_timeout < std::chrono::nanoseconds::zero()) fail("block_timeout is negative");
  if (deadline < std::chrono::nanoseconds::zero()) fail("deadline is negative");
  if (ros2_frame_id.size() > 255) fail("ros2_frame_id is longer than 255 characters");
  if (ros2 && pattern == Pattern::push_pull) fail("ros2 = true is for PUB-SUB topics (ROS 2 has no PUSH-PULL)");
  if (ros2 && pattern == Pattern::req_rep)
    fail("ros2 = true is for PUB-SUB topics (REQ-REP as ROS 2 services is not supported yet)");
  if (bridge_dds && pattern != Pattern::pub_sub) {
    fail(std::string("bridge_dds = true is for PUB-SUB topics, not ") + std::string(to_string(pattern)) +
         " (a " + std::string(to_string(pattern)) + " topic with ends on other hosts uses transport = dds)");
  }
}

// ---- DDS settings -----------------------------------------------------------------------------

namespace {

std::vector<std::string> parse_list(std::string_view text) {
  std::vector<std::string> items;
  std::string current;
  auto flush = [&] {
    const auto item = trim(current);
    if (!item.empty()) items.emplace_back(item);
    current.clear();
  };
  for (const char c : text) {
    if (c == ',' || c == ' ' || c == ';')
      flush();
    else
      current += c;
  }
  flush();
  return items;
}

// Addresses and interface names go into XML attributes: allow what they consist of.
void check_token(const std::string& item, const char* what) {
  if (item.empty() || item.size() > 255) throw Error(std::string("bad ") + what + " '" + item + "'");
  for (const char c : item) {
    const bool ok = std::isalnum(static_cast<unsigned char>(c)) || c == '.' || c == ':' || c == '-' ||
                    c == '_' || c == '[' || c == ']' || c == '%';
    if (!ok)
      throw Error(std::string("bad ") + what + " '" + item + "' (character '" + std::string(1, c) + "')");
  }
}

bool is_ipv4_loopback(const std::string& address) {
  return address.rfind("127.", 0) == 0;
}

}  // namespace

void DdsSettings::validate() const {
  if (domain_id < -1 || domain_id > 232)
    throw Error("dds: domain_id " + std::to_string(domain_id) + " is outside 0 ... 232");
  if (max_participants < 1 || max_participants > 120) {
    throw Error("dds: max_participants " + std::to_string(max_participants) + " is outside 1 ... 120");
  }
  if (fragment_size != 0 && (fragment_size < 1024 || fragment_size > 65000)) {
    throw Error("dds: fragment_size " + std::to_string(fragment_size) + " is outside 1024 ... 65000 bytes");
  }
  if (socket_buffer > (std::size_t{1} << 30)) throw Error("dds: socket_buffer above 1 GiB");
  if (match_grace < std::chrono::nanoseconds::zero()) throw Error("dds: match_grace is negative");
  for (const auto& item : interfaces) check_token(item, "dds interface");
  for (const auto& item : peers) check_token(item, "dds peer");
}

namespace {

void set_domain_id(DdsSettings& settings, std::string_view value) {
  // Range-checked before the cast: 4294967295 must not wrap to -1 ("unset").
  const std::uint32_t id = parse_count(value, "domain_id");
  if (id > 232) throw Error("dds: domain_id " + std::to_string(id) + " is outside 0 ... 232");
  settings.domain_id = static_cast<int>(id);
}

// Every key of the [dds] section, in the order of the documentation.
const std::array<OptionKey<DdsSettings>, 9> dds_key_table{{
    {"domain_id", "Cyclone DDS domain id, 0 ... 232", set_domain_id},
    {"interfaces", "network interfaces (names or addresses), comma-separated",
     [](DdsSettings& d, std::string_view v) { d.interfaces = parse_list(v); }},
    {"peers", "static unicast peers (addresses), comma-separated",
     [](DdsSettings& d, std::string_view v) { d.peers = parse_list(v); }},
    {"multicast", "true/false: allow multicast (discovery and data)",
     [](DdsSettings& d, std::string_view v) { d.multicast = parse_bool(v); }},
    {"max_participants", "processes per host and domain, 1 ... 120",
     [](DdsSettings& d, std::string_view v) { d.max_participants = parse_count(v, "max_participants"); }},
    {"fragment_size", "DDSI fragment (a size), 1024 ... 65000 bytes; 0 = tuned default",
     [](DdsSettings& d, std::string_view v) { d.fragment_size = parse_size(v); }},
    {"socket_buffer", "socket receive/send buffer (a size); 0 = tuned default",
     [](DdsSettings& d, std::string_view v) { d.socket_buffer = parse_size(v); }},
    {"config", "raw Cyclone XML or a file:// URI; replaces every other key",
     [](DdsSettings& d, std::string_view v) { d.config = std::string(trim(v)); }},
    {"match_grace", "how long a PUSH-PULL or REQ-REP reader is matched before it gets work (a duration)",
     [](DdsSettings& d, std::string_view v) { d.match_grace = parse_duration(v); }},
}};

}  // namespace

std::span<const OptionKey<DdsSettings>> dds_keys() noexcept {
  return dds_key_table;
}

std::string_view dds_option_keys() noexcept {
  static const std::string keys = join_keys(dds_key_table);
  return keys;
}

void set_dds_option(DdsSettings& settings, std::string_view key, std::string_view value) {
  try {
    const auto* entry = find_key(dds_key_table, key);
    if (entry == nullptr) throw Error("unknown key (allowed: " + std::string(dds_option_keys()) + ")");
    entry->set(settings, value);
    settings.validate();
  } catch (const Error& error) {
    throw Error("dds key '" + std::string(key) + "': " + error.what());
  }
}

std::uint32_t dds_domain_id(const DdsSettings& settings) {
  if (settings.domain_id >= 0) return static_cast<std::uint32_t>(settings.domain_id);
  if (const char* env = std::getenv("ICOM_DDS_DOMAIN"); env != nullptr && *env != '\0') {
    const auto id = parse_count(env, "ICOM_DDS_DOMAIN");
    if (id > 232) throw Error("ICOM_DDS_DOMAIN " + std::to_string(id) + " is outside 0 ... 232");
    return id;
  }
  return 0;
}

std::string cyclone_config(const DdsSettings& settings) {
  settings.validate();
  if (!settings.config.empty()) return settings.config;
  const bool explicit_network = !settings.interfaces.empty() || !settings.peers.empty();
  if (!explicit_network) {
    if (const char* uri = std::getenv("CYCLONEDDS_URI"); uri != nullptr && *uri != '\0') return {};
  }
  const std::vector<std::string> interfaces =
      settings.interfaces.empty() ? std::vector<std::string>{"lo"} : settings.interfaces;
  const std::vector<std::string> peers =
      settings.peers.empty() ? std::vector<std::string>{"127.0.0.1"} : settings.peers;
  bool loopback = true;
  for (const auto& name : interfaces) loopback = loopback && (name == "lo" || is_ipv4_loopback(name));
  // Tuning (docs/icom.md, "DDS transport"): on loopback (MTU 64 KiB) large fragments cut the
  // per-datagram cost of big samples; elsewhere Cyclone's defaults keep datagrams below the
  // path MTU.
  std::size_t fragment = settings.fragment_size;
  if (fragment == 0 && loopback) fragment = 61440;
  const std::size_t buffer = settings.socket_buffer != 0 ? settings.socket_buffer : std::size_t{4} << 20;

  std::string xml = "<CycloneDDS><Domain Id=\"any\"><General><Interfaces>";
  for (const auto& name : interfaces) {
    const bool address = !name.empty() && (std::isdigit(static_cast<unsigned char>(name[0])) ||
                                           name.find(':') != std::string::npos);
    xml += address ? "<NetworkInterface address=\"" + name + "\"/>"
                   : "<NetworkInterface name=\"" + name + "\"/>";
  }
  xml += "</Interfaces><AllowMulticast>";
  xml += settings.multicast ? "true" : "false";
  xml += "</AllowMulticast>";
  if (fragment != 0) {
    xml += "<FragmentSize>" + std::to_string(fragment) + "B</FragmentSize>";
    xml += "<MaxMessageSize>" + std::to_string(std::max<std::size_t>(fragment + 1024, 14720)) +
           "B</MaxMessageSize>";
  }
  xml += "</General><Discovery><ParticipantIndex>auto</ParticipantIndex><Peers>";
  for (const auto& peer : peers) xml += "<Peer Address=\"" + peer + "\"/>";
  xml += "</Peers><MaxAutoParticipantIndex>" + std::to_string(settings.max_participants - 1) +
         "</MaxAutoParticipantIndex></Discovery>";
  xml += "<Internal><SocketReceiveBufferSize min=\"default\" max=\"" + std::to_string(buffer) +
         "B\"/><SocketSendBufferSize min=\"default\" max=\"" + std::to_string(buffer) + "B\"/></Internal>";
  xml += "</Domain></CycloneDDS>";
  return xml;
}

}  // namespace icom
