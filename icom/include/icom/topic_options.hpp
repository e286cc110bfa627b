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
#include <string>
#include <string_view>

namespace icom {

/// @brief Which transport carries a topic.
enum class Transport : std::uint8_t {
  inproc,     ///< threads of one process: hands over references (zero copy)
  shm,        ///< processes of one host: a POSIX shared-memory segment (zero copy)
  dds,        ///< hosts: Cyclone DDS, deep copy (not available yet)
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

/// @brief Configuration of one topic as seen by one endpoint.
///
/// Every endpoint of a topic must agree on the message type, pattern, depth, policy,
/// max_payload, max_held and max_endpoints: the first one fixes them, a mismatching one is
/// refused with icom::Error. wait and block_timeout are per endpoint.
/// Thread-safety: a value type.
struct TopicOptions {
  std::string name;                                ///< topic name, e.g. "stereo/raw"
  Transport transport = Transport::automatic;
  Pattern pattern = Pattern::pub_sub;              ///< overwritten by the endpoint kind
  std::uint32_t depth = 2;                         ///< queue length (2 = double buffering)
  Policy policy = Policy::keep_latest;
  std::size_t max_payload = 4u << 20;              ///< Frame payload bytes (structs: sizeof(T))
  std::chrono::nanoseconds block_timeout = std::chrono::seconds(1);  ///< loan/publish wait (block)
  WaitStrategy wait = WaitStrategy::block;
  std::uint32_t max_held = 4;       ///< slots beyond depth for loans and samples being held
  std::uint32_t max_endpoints = 32; ///< endpoints that may attach to the topic at once

  /// @brief Checks ranges and the name; throws icom::Error naming the topic and the key.
  void validate() const;
};

/// @brief Sets one option from its configuration key and text value.
///
/// Keys: `transport`, `depth`, `policy`, `max_payload` (bytes, or with KiB/MiB/GiB/kB/MB/GB),
/// `wait`, `block_timeout` (ns/us/ms/s), `max_held`, `max_endpoints`.
/// @throws icom::Error for an unknown key or a bad value, naming both.
void set_option(TopicOptions& options, std::string_view key, std::string_view value);

/// @brief The configuration keys set_option() accepts.
std::string_view option_keys() noexcept;

/// @throws icom::Error naming the bad value and the allowed ones.
Transport parse_transport(std::string_view text);
Pattern parse_pattern(std::string_view text);
Policy parse_policy(std::string_view text);
WaitStrategy parse_wait_strategy(std::string_view text);
/// @brief "4194304", "64KiB", "4 MiB", "1.5MB"; throws icom::Error.
std::size_t parse_size(std::string_view text);
/// @brief "250ms", "2s", "100us", "0"; throws icom::Error.
std::chrono::nanoseconds parse_duration(std::string_view text);

std::string_view to_string(Transport value) noexcept;
std::string_view to_string(Pattern value) noexcept;
std::string_view to_string(Policy value) noexcept;
std::string_view to_string(WaitStrategy value) noexcept;

}  // namespace icom
