#pragma once
/// @file domain.hpp
/// @brief Domain: the communication context of one system; creates every endpoint.

#include <memory>
#include <string>
#include <string_view>
#include <type_traits>

#include "icom/internal/topic_transport.hpp"
#include "icom/internal/type_ops.hpp"
#include "icom/message_traits.hpp"
#include "icom/publisher.hpp"
#include "icom/puller.hpp"
#include "icom/pusher.hpp"
#include "icom/replier.hpp"
#include "icom/requester.hpp"
#include "icom/subscriber.hpp"
#include "icom/topic_options.hpp"

namespace icom {

namespace internal {
class DomainState;
}

/// @brief The transports of one system: the registry of its in-process topics and the scope
/// of its shared-memory segments (`icom.<uid>.<system>...`, see icom/shm_names.hpp), so two
/// systems in one process, or on one host, never see each other's topics.
///
/// compage creates one Domain per running system. Endpoints keep what they need alive, so
/// they may outlive the Domain object; destroying or shutting down the Domain stops them.
/// @code
///   icom::Domain domain("demo");
///   auto pub = domain.publisher<Pose>({.name = "robot/pose", .transport = icom::Transport::shm});
///   auto sub = domain.subscriber<Pose>({.name = "robot/pose", .transport = icom::Transport::shm});
///   pub.publish(Pose{1, 2, 3});
///   if (auto sample = sub.receive(std::chrono::milliseconds(100))) use(*sample.value());
/// @endcode
/// Thread-safety: all members are thread-safe.
class Domain {
 public:
  /// @param system the system's name: scopes segment names (letters, digits, `._-`).
  /// @param automatic what Transport::automatic means in this domain: shm (the default)
  ///        reaches other processes too; inproc suits a system that is one process.
  /// @throws icom::Error for an empty name or an automatic transport that is itself automatic.
  explicit Domain(std::string system = "default", Transport automatic = Transport::shm);
  /// @param dds how this domain's `dds` topics reach other hosts (domain id, interfaces,
  ///        peers); see DdsSettings. Cyclone DDS starts with the first `dds` endpoint.
  /// @throws icom::Error as above, or for bad DDS settings.
  Domain(std::string system, Transport automatic, DdsSettings dds);
  /// Shuts down (see shutdown()).
  ~Domain();
  Domain(Domain&&) noexcept;
  Domain& operator=(Domain&&) noexcept;
  Domain(const Domain&) = delete;
  Domain& operator=(const Domain&) = delete;

  const std::string& system() const noexcept;
  Transport automatic_transport() const noexcept;
  const DdsSettings& dds_settings() const noexcept;

  /// @name Endpoints
  /// Each attaches to (or creates) the topic `options.name`; `options.pattern` is set by the
  /// kind of endpoint. @throws icom::Error for bad options, a topic carrying another type or
  /// pattern or geometry, a segment that cannot be created or attached, or a shut-down domain.
  /// @{
  template <class T>
  Publisher<T> publisher(TopicOptions options) {
    auto spec = spec_of<T>(options);
    return Publisher<T>(open(std::move(options), Pattern::pub_sub, internal::Role::writer, spec));
  }
  template <class T>
  Subscriber<T> subscriber(TopicOptions options) {
    auto spec = spec_of<T>(options);
    return Subscriber<T>(open(std::move(options), Pattern::pub_sub, internal::Role::subscriber, spec));
  }
  template <class T>
  Pusher<T> pusher(TopicOptions options) {
    auto spec = spec_of<T>(options);
    return Pusher<T>(open(std::move(options), Pattern::push_pull, internal::Role::writer, spec));
  }
  template <class T>
  Puller<T> puller(TopicOptions options) {
    auto spec = spec_of<T>(options);
    return Puller<T>(open(std::move(options), Pattern::push_pull, internal::Role::puller, spec));
  }
  template <class Req, class Rep>
  Requester<Req, Rep> requester(TopicOptions options) {
    auto spec = spec_of<Req, Rep>(options);
    return Requester<Req, Rep>(open(std::move(options), Pattern::req_rep, internal::Role::requester, spec));
  }
  template <class Req, class Rep>
  Replier<Req, Rep> replier(TopicOptions options) {
    auto spec = spec_of<Req, Rep>(options);
    return Replier<Req, Rep>(open(std::move(options), Pattern::req_rep, internal::Role::replier, spec));
  }
  /// @}

  /// @brief Closes every endpoint of this domain: blocked waits return Errc::stopped at
  /// once, later calls too; creating endpoints then throws. Idempotent.
  void shutdown() noexcept;
  bool is_shut_down() const noexcept;

  /// @brief The file (full path, see icom/shm_names.hpp) of a topic's shm segment, for tools.
  std::string segment_name(std::string_view topic) const;

 private:
  // The name a topic remembers its type by: a generated type's IDL name with the hash of its
  // definition (two builds with different definitions of one name do not share a topic).
  template <class T>
  static std::string identity_of() {
    if constexpr (idl::Struct<T>) {
      return std::string(idl::Traits<T>::name) + " #" + internal::hex_hash(idl::describe<T>()->hash);
    } else {
      return std::string(MessageTraits<T>::name);
    }
  }
  // The lane's part of a spec: its largest message and, for generated types, their ops.
  template <class T>
  static void lane_of(internal::TopicSpec& spec, int lane, const TopicOptions& options) {
    if constexpr (idl::Struct<T>) spec.ops[lane] = &internal::type_ops<T>();
    // Variable types: sized by open() once the transport is known (see sized_for).
    spec.message_size[lane] = idl::Variable<T> ? 0 : sizeof(T);
    (void)options;
  }
  template <class T>
  static internal::TopicSpec spec_of(const TopicOptions& options) {
    static_assert(Message<T>,
                  "icom messages are icom::Frame, trivially copyable structs or generated (IDL) types");
    internal::TopicSpec spec;
    spec.identity = identity_of<T>();
    if constexpr (std::is_same_v<T, Frame>) {
      spec.frame = true;
      spec.message_size[0] = sizeof(FrameHeader) + options.max_payload;
    } else {
      lane_of<T>(spec, 0, options);
    }
    return spec;
  }
  template <class Req, class Rep>
  static internal::TopicSpec spec_of(const TopicOptions& options) {
    internal::TopicSpec spec;
    spec.identity = identity_of<Req>() + " -> " + identity_of<Rep>();
    lane_of<Req>(spec, 0, options);
    lane_of<Rep>(spec, 1, options);
    return spec;
  }
  std::shared_ptr<internal::TopicTransport> open(TopicOptions options, Pattern pattern, internal::Role role,
                                                 const internal::TopicSpec& spec);

  std::shared_ptr<internal::DomainState> state_;
};

}  // namespace icom
