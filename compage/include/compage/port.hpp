#pragma once
/// @file port.hpp
/// @brief The endpoints a component declares, so a system's wiring is checked before it runs.
///
/// @code
///   static compage::Ports ports() {
///     return {compage::Port::subscriber<icom::Frame>("frames", "raw stereo frames"),
///             compage::Port::publisher<Disparity>("disparity", "the disparity map")};
///   }
/// @endcode
/// In the .ini, outputs (publisher, pusher, requester) are wired with `out.NAME = topic`,
/// inputs (subscriber, puller, replier) with `in.NAME = topic`.

#include <string>
#include <string_view>
#include <vector>

#include <icom/message_traits.hpp>

namespace compage {

/// @brief What an endpoint does on its topic.
enum class PortKind {
  publisher,   ///< PUB-SUB writer (out)
  subscriber,  ///< PUB-SUB reader (in)
  pusher,      ///< PUSH-PULL writer (out)
  puller,      ///< PUSH-PULL reader (in)
  requester,   ///< REQ-REP client (out)
  replier,     ///< REQ-REP server (in)
};
const char* to_string(PortKind kind) noexcept;
/// True for publisher, pusher and requester (wired with `out.`).
bool is_output(PortKind kind) noexcept;

/// @brief Declaration of one endpoint: name, kind, message type.
/// Thread-safety: a value type.
struct Port {
  std::string name;
  PortKind kind = PortKind::publisher;
  std::string type;  ///< message type identity (icom::MessageTraits), "Req -> Rep" for REQ-REP
  std::string description;

  template <class T>
  static Port publisher(std::string name, std::string description = {}) {
    return {std::move(name), PortKind::publisher, std::string(icom::MessageTraits<T>::name), std::move(description)};
  }
  template <class T>
  static Port subscriber(std::string name, std::string description = {}) {
    return {std::move(name), PortKind::subscriber, std::string(icom::MessageTraits<T>::name), std::move(description)};
  }
  template <class T>
  static Port pusher(std::string name, std::string description = {}) {
    return {std::move(name), PortKind::pusher, std::string(icom::MessageTraits<T>::name), std::move(description)};
  }
  template <class T>
  static Port puller(std::string name, std::string description = {}) {
    return {std::move(name), PortKind::puller, std::string(icom::MessageTraits<T>::name), std::move(description)};
  }
  template <class Req, class Rep>
  static Port requester(std::string name, std::string description = {}) {
    return {std::move(name), PortKind::requester, request_reply_type<Req, Rep>(), std::move(description)};
  }
  template <class Req, class Rep>
  static Port replier(std::string name, std::string description = {}) {
    return {std::move(name), PortKind::replier, request_reply_type<Req, Rep>(), std::move(description)};
  }

  template <class Req, class Rep>
  static std::string request_reply_type() {
    return std::string(icom::MessageTraits<Req>::name) + " -> " + std::string(icom::MessageTraits<Rep>::name);
  }
};

using Ports = std::vector<Port>;

}  // namespace compage
