#pragma once
/// @file topic_options.hpp
/// @brief How a topic is carried: transport, depth, policy, sizes, timeouts, wait strategy.
///
/// The keys of a compage `[topic:NAME]` section map one to one onto TopicOptions through
/// set_option(); each parse_* helper throws icom::Error naming the bad value and the allowed
/// ones.

#include <chrono>
#include <cstddef>
#include <cstdint>
#include <functional>
#include <span>
#include <string>
#include <string_view>
#include <vector>

#include "icom/units.hpp"  // parse_duration, parse_size: the grammar of sizes and durations

namespace icom {

/// @brief Which transport carries a topic.
enum class Transport : std::uint8_t {
  inproc,     ///< threads of one process: hands over references (zero copy)
  shm,        ///< processes of one host: a POSIX shared-memory segment (zero copy)
  dds,        ///< hosts: Cyclone DDS, deep copy (see docs/icom.md, "DDS transport")
  automatic,  ///< the Domain's choice (see Domain); written `auto` in configuration
};

/// @brief The messaging pattern of a topic; set by the kind of endpoint that is created.
enum class Pattern : std::uint8_t {
  pub_sub,    ///< every subscriber gets every message (subject to the policy)
  push_pull,  ///< each message reaches exactly one puller
  req_rep,    ///< correlated requests and replies
};

/// @brief What a writer does when the queue is full.
enum class Policy : std::uint8_t {
  keep_latest,  ///< never wait: the oldest queued message gives way; slow readers skip
  block,        ///< wait (up to block_timeout) until every reader has taken the oldest
};

/// @brief How an endpoint waits for a message or a free slot.
enum class WaitStrategy : std::uint8_t {
  block,            ///< sleep in the kernel (futex): no CPU burnt while idle
  spin_then_block,  ///< spin briefly, then sleep: low latency for bursts
  busy_poll,        ///< spin until the deadline: lowest latency, burns a core
};

/// @brief DDS reliability of a topic (Transport::dds only).
enum class Reliability : std::uint8_t {
  reliable,     ///< retransmits until acknowledged (default)
  best_effort,  ///< sends once; a lost fragment loses the sample
};

/// @brief DDS durability of a topic (Transport::dds only).
enum class Durability : std::uint8_t {
  volatile_,        ///< late joiners see only what is published after they matched (default)
  transient_local,  ///< the writer keeps its last `depth` messages for late joiners
};

/// @brief Configuration of one topic as seen by one endpoint.
///
/// Every endpoint of a topic must agree on the message type, pattern, depth, policy,
/// max_payload, max_held and max_endpoints: the first one fixes them, a mismatching one is
/// refused with icom::Error. wait and block_timeout are per endpoint.
/// Thread-safety: a value type.
struct TopicOptions {
  std::string name;  ///< topic name, e.g. "stereo/raw"
  Transport transport = Transport::automatic;
  Pattern pattern = Pattern::pub_sub;  ///< overwritten by the endpoint kind
  std::uint32_t depth = 2;             ///< queue length (2 = double buffering)
  Policy policy = Policy::keep_latest;
  std::size_t max_payload = 4u << 20;  ///< Frame payload bytes (structs: sizeof(T))
  std::chrono::nanoseconds block_timeout = std::chrono::seconds(1);  ///< loan/publish wait (block)
  WaitStrategy wait = WaitStrategy::block;
  std::uint32_t max_held = 4;        ///< slots beyond depth for loans and samples being held
  std::uint32_t max_endpoints = 32;  ///< endpoints that may attach to the topic at once
  /// Per endpoint (inproc and shm): a writer stamps each message's publish time
  /// (Sample::publish_time_ns(), CLOCK_MONOTONIC) and a reader times what it takes for its
  /// latency statistics. `false` does neither: publish_time_ns() is 0 for what this writer
  /// publishes and this reader records no latency. It saves a clock read per message on the
  /// writer's critical path (a TSC read, ~25 ns on a VM): for busy-poll endpoints on dedicated
  /// cores (docs/benchmarks.md). DDS endpoints always stamp.
  bool timestamps = true;

  /// @name DDS quality of service (Transport::dds only; ignored by inproc and shm)
  /// History is `depth` (KEEP_LAST) under keep_latest and KEEP_ALL under block.
  /// @{
  Reliability reliability = Reliability::reliable;
  Durability durability = Durability::volatile_;
  std::chrono::nanoseconds deadline{0};  ///< DDS deadline period; 0 = none
  /// ROS 2 interop (frames, PUB-SUB): the topic is `rt/<name>` of type
  /// `sensor_msgs::msg::dds_::Image_` in the default partition, readable by ROS 2 nodes.
  bool ros2 = false;
  std::string ros2_frame_id{};  ///< std_msgs/Header frame_id of published images
  /// Bridging (PUB-SUB writers on inproc or shm): the publisher also writes every message
  /// to DDS, on the DDS topic, type and QoS a `transport = dds` endpoint of this topic uses,
  /// so local subscribers read zero copy and `dds` subscribers on other hosts get it too.
  /// Ignored by readers and by `dds` writers; Domain refuses it on PUSH-PULL and REQ-REP.
  bool bridge_dds = false;
  /// @}

  /// @brief Checks ranges and the name; throws icom::Error naming the topic and the key.
  void validate() const;
};

/// @brief Sets one option from its configuration key and text value.
///
/// Keys: `transport`, `depth`, `policy`, `max_payload` (bytes, or with KiB/MiB/GiB/kB/MB/GB),
/// `wait`, `block_timeout` (a duration, see units.hpp), `max_held`, `max_endpoints`, `timestamps`
/// (true/false); DDS: `reliability` (reliable, best_effort), `durability` (volatile, transient_local),
/// `deadline` (a duration), `ros2` (true/false), `ros2_frame_id`, `bridge_dds` (true/false); `dds_type =
/// sensor_msgs/Image` is the same as `ros2 = true`.
/// @throws icom::Error for an unknown key or a bad value, naming both.
void set_option(TopicOptions& options, std::string_view key, std::string_view value);

/// @brief A configuration key of `Target` (TopicOptions or DdsSettings): its name, one line of
/// documentation, and the function that parses a value and stores it into `Target`.
template <class Target>
struct OptionKey {
  std::string_view key;
  std::string_view doc;
  void (*set)(Target& target, std::string_view value);  ///< throws icom::Error naming the value
};

/// @brief Every key set_option() accepts, in the order of the documentation.
std::span<const OptionKey<TopicOptions>> topic_keys() noexcept;
/// @brief The keys of topic_keys(), comma-separated.
std::string_view option_keys() noexcept;

/// @throws icom::Error naming the bad value and the allowed ones.
Transport parse_transport(std::string_view text);
Pattern parse_pattern(std::string_view text);
Policy parse_policy(std::string_view text);
WaitStrategy parse_wait_strategy(std::string_view text);

std::string_view to_string(Transport value) noexcept;
std::string_view to_string(Pattern value) noexcept;
std::string_view to_string(Policy value) noexcept;
std::string_view to_string(WaitStrategy value) noexcept;
Reliability parse_reliability(std::string_view text);
Durability parse_durability(std::string_view text);
/// @brief "true"/"false", "yes"/"no", "on"/"off", "1"/"0"; throws icom::Error.
bool parse_bool(std::string_view text);
std::string_view to_string(Reliability value) noexcept;
std::string_view to_string(Durability value) noexcept;

/// @brief Domain-wide settings of the DDS transport: which Cyclone DDS domain, on which
/// network interfaces, finding which peers. Given to Domain's constructor; a Domain that
/// never opens a `dds` topic never starts Cyclone.
///
/// Which Cyclone configuration is used, first match wins:
/// 1. `config` (raw Cyclone XML or a `file://` URI) when not empty;
/// 2. the generated one when `interfaces` or `peers` is set;
/// 3. `$CYCLONEDDS_URI` when set;
/// 4. the default: loopback only (`lo`), no multicast, static peer 127.0.0.1, with socket
///    buffers and fragment size tuned for loopback (see cyclone_config()).
/// Thread-safety: a value type.
struct DdsSettings {
  /// Cyclone DDS domain id, 0 ... 232; -1: `$ICOM_DDS_DOMAIN` if set, else 0.
  int domain_id = -1;
  std::vector<std::string> interfaces;  ///< interface names or addresses; empty: `lo`
  std::vector<std::string> peers;       ///< static unicast peers (addresses); empty: 127.0.0.1
  bool multicast = false;               ///< allow multicast (discovery and data)
  std::uint32_t max_participants = 32;  ///< processes per host and domain (MaxAutoParticipantIndex + 1)
  std::size_t fragment_size =
      0;  ///< DDSI fragment bytes; 0: tuned default (loopback: 61 KiB, else Cyclone's)
  std::size_t socket_buffer = 0;  ///< socket receive/send buffer bytes; 0: tuned default (8 MiB)
  std::string config;             ///< raw Cyclone XML / URI, replaces everything above
  /// Readers of PUSH-PULL and REQ-REP are given work only after they have been matched this
  /// long (lets the reader finish matching the writer; see docs/icom.md).
  std::chrono::nanoseconds match_grace = std::chrono::milliseconds(100);
  /// Where errors about received data go (rejected samples); empty: standard error.
  /// Rate-limited: the first 20 messages, then every 1000th. May be called from any thread.
  std::function<void(std::string_view)> log;

  /// @brief Checks ranges; throws icom::Error naming the key.
  void validate() const;
};

/// @brief Sets one DDS setting from its configuration key and text value. Keys: `domain_id`,
/// `interfaces` and `peers` (comma-separated lists), `multicast`, `max_participants`,
/// `fragment_size`, `socket_buffer` (sizes), `config`, `match_grace` (a duration).
/// @throws icom::Error for an unknown key or a bad value, naming both.
void set_dds_option(DdsSettings& settings, std::string_view key, std::string_view value);
/// @brief Every key set_dds_option() accepts, in the order of the documentation.
std::span<const OptionKey<DdsSettings>> dds_keys() noexcept;
/// @brief The keys of dds_keys(), comma-separated.
std::string_view dds_option_keys() noexcept;
/// @brief The Cyclone XML configuration `settings` stand for (case 2 and 4 above), or
/// `settings.config` when set; empty when `$CYCLONEDDS_URI` is what will be used.
std::string cyclone_config(const DdsSettings& settings);
/// @brief The Cyclone domain id `settings` stand for (resolves -1).
std::uint32_t dds_domain_id(const DdsSettings& settings);

}  // namespace icom
