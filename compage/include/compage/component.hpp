#pragma once
/// @file component.hpp
/// @brief Writing a component: the Component base classes, its Context, and the registration
/// macro.
///
/// @code
///   class Counter : public compage::PeriodicComponent {
///    public:
///     static compage::Schema parameters() {
///       return {compage::Parameter::integer("step", 1, "increment per tick")};
///     }
///     explicit Counter(compage::Context& ctx) : PeriodicComponent(ctx), step_(param<int>("step")) {}
///     void step() override { value_ += step_; log().info("value {}", value_); }
///    private:
///     int step_;
///     long value_ = 0;
///   };
///   COMPAGE_COMPONENT(counter, Counter, "counts up at a fixed rate")
/// @endcode

#include <chrono>
#include <cstddef>
#include <memory>
#include <stop_token>
#include <string>
#include <string_view>
#include <type_traits>

#include <spdlog/logger.h>

#include <icom/domain.hpp>
#include <icom/endpoint_monitor.hpp>

#include "compage/descriptor.hpp"
#include "compage/parameter.hpp"
#include "compage/port.hpp"
#include "compage/statistics.hpp"

namespace compage {

class PeriodicComponent;
namespace detail {
class InstanceCore;
}

/// @brief Everything an instance gets from compage: its name, parameters, logger and stop
/// signal. Passed to the component's constructor and valid for the component's lifetime.
///
/// Thread-safety: const members may be called from any thread; request_stop() and
/// request_system_stop() are thread-safe.
class Context {
 public:
  using Clock = std::chrono::steady_clock;

  explicit Context(detail::InstanceCore& core) noexcept : core_(&core) {}

  /// The instance name: the section's name, with `#<replica>` appended when replicated.
  const std::string& instance_name() const noexcept;
  /// The component (type) name, as in `[component:instance]`.
  const std::string& component_name() const noexcept;
  /// Replica index, 0 ... replicas() - 1.
  std::size_t replica() const noexcept;
  std::size_t replicas() const noexcept;

  const ParameterSet& parameters() const noexcept;
  /// @brief Typed parameter access; see ParameterSet::get.
  template <class T>
  T param(std::string_view name) const {
    return parameters().get<T>(name);
  }

  /// @name Endpoints
  /// The endpoint of a declared port, wired to the topic the .ini names for it
  /// (`out.NAME = topic` / `in.NAME = topic`) with that topic's options.
  /// @throws Error if the port is not declared with this kind and type (a component bug),
  /// icom::Error if the topic cannot be opened.
  /// @{
  template <class T>
  icom::Publisher<T> publisher(std::string_view port) const {
    auto endpoint = domain().publisher<T>(topic_options(port, PortKind::publisher, Port::publisher<T>("").type));
    track(port, PortKind::publisher, endpoint.monitor());
    return endpoint;
  }
  template <class T>
  icom::Subscriber<T> subscriber(std::string_view port) const {
    auto endpoint = domain().subscriber<T>(topic_options(port, PortKind::subscriber, Port::subscriber<T>("").type));
    track(port, PortKind::subscriber, endpoint.monitor());
    return endpoint;
  }
  template <class T>
  icom::Pusher<T> pusher(std::string_view port) const {
    auto endpoint = domain().pusher<T>(topic_options(port, PortKind::pusher, Port::pusher<T>("").type));
    track(port, PortKind::pusher, endpoint.monitor());
    return endpoint;
  }
  template <class T>
  icom::Puller<T> puller(std::string_view port) const {
    auto endpoint = domain().puller<T>(topic_options(port, PortKind::puller, Port::puller<T>("").type));
    track(port, PortKind::puller, endpoint.monitor());
    return endpoint;
  }
  template <class Req, class Rep>
  icom::Requester<Req, Rep> requester(std::string_view port) const {
    auto endpoint = domain().requester<Req, Rep>(
        topic_options(port, PortKind::requester, Port::request_reply_type<Req, Rep>()));
    track(port, PortKind::requester, endpoint.monitor());
    return endpoint;
  }
  template <class Req, class Rep>
  icom::Replier<Req, Rep> replier(std::string_view port) const {
    auto endpoint =
        domain().replier<Req, Rep>(topic_options(port, PortKind::replier, Port::request_reply_type<Req, Rep>()));
    track(port, PortKind::replier, endpoint.monitor());
    return endpoint;
  }
  /// @}
  /// Registers an endpoint of `port` so the system's status shows its statistics (the typed
  /// functions above do it; call it for endpoints opened on domain() directly).
  void track(std::string_view port, PortKind kind, icom::EndpointMonitor monitor) const;
  /// The system's icom domain (for topics not declared as ports, e.g. dynamic ones).
  icom::Domain& domain() const noexcept;
  /// @brief The options of the topic a port is wired to (what the endpoint functions use).
  icom::TopicOptions topic_options(std::string_view port, PortKind kind, std::string_view type) const;

  /// The instance's logger (named after the instance).
  spdlog::logger& log() const noexcept;
  std::shared_ptr<spdlog::logger> logger() const noexcept;

  /// Set when the instance is asked to stop (shutdown, a signal, or request_stop()).
  std::stop_token stop_token() const noexcept;
  bool stop_requested() const noexcept { return stop_token().stop_requested(); }
  /// Sleeps, returning early (false) when a stop is requested.
  bool sleep_for(Duration duration) const;
  bool sleep_until(Clock::time_point deadline) const;

  /// This instance is done: its loop ends, the rest of the system carries on. When every
  /// instance is done, the system stops by itself.
  void request_stop() noexcept;
  /// Ask the whole system to shut down (orderly, as on SIGTERM): every process of it, also when
  /// this instance runs in a process group (the group tells its launcher as it exits).
  void request_system_stop() noexcept;

  /// Configured period of a periodic component (0 for free-running ones).
  Duration period() const noexcept;
  /// Statistics of this instance's loop so far.
  LoopStatistics statistics() const;

  /// @brief RAII timer for one iteration of a free-running loop, so it gets statistics too.
  class Iteration {
   public:
    explicit Iteration(const Context& ctx) noexcept : recorder_(ctx.recorder()), start_(Clock::now()) {}
    ~Iteration() { recorder_.record(start_, start_, Clock::now()); }
    Iteration(const Iteration&) = delete;
    Iteration& operator=(const Iteration&) = delete;

   private:
    LoopRecorder& recorder_;
    Clock::time_point start_;
  };
  Iteration measure_iteration() const noexcept { return Iteration(*this); }

 private:
  friend class PeriodicComponent;
  LoopRecorder& recorder() const noexcept;
  void run_periodic(PeriodicComponent& component);
  detail::InstanceCore* core_;
};

/// @brief Base of free-running components: override run(), return when stop is requested.
///
/// Construction is initialisation (throw to fail it), destruction is exit, run() is the work.
/// Thread-safety: each instance lives in one thread; compage never calls it concurrently.
class Component {
 public:
  explicit Component(Context& context) noexcept : context_(context) {}
  virtual ~Component() = default;
  Component(const Component&) = delete;
  Component& operator=(const Component&) = delete;

  /// The work. Returning ends this instance's loop (it stays alive until shutdown).
  /// Exceptions are caught at the component boundary and mark the instance failed.
  virtual void run() = 0;

 protected:
  Context& context() const noexcept { return context_; }
  const std::string& name() const noexcept { return context_.instance_name(); }
  spdlog::logger& log() const noexcept { return context_.log(); }
  bool stop_requested() const noexcept { return context_.stop_requested(); }
  template <class T>
  T param(std::string_view param_name) const {
    return context_.param<T>(param_name);
  }

 private:
  Context& context_;
};

/// @brief Base of periodic components: override step(); compage calls it at the configured
/// rate (`rate_hz` or `period` in the .ini) with absolute-time sleeps, so the period does not
/// drift, and records period, execution time, jitter and overruns.
class PeriodicComponent : public Component {
 public:
  using Component::Component;
  /// One iteration. Exceptions mark the instance failed.
  virtual void step() = 0;
  void run() final { context().run_periodic(*this); }
};

namespace detail {

template <class T>
const void* schema_of() {
  static const Schema schema = [] {
    if constexpr (requires { { T::parameters() } -> std::convertible_to<Schema>; }) {
      return Schema(T::parameters());
    } else {
      return Schema{};
    }
  }();
  return &schema;
}

template <class T>
const void* ports_of() {
  static const Ports ports = [] {
    if constexpr (requires { { T::ports() } -> std::convertible_to<Ports>; }) {
      return Ports(T::ports());
    } else {
      return Ports{};
    }
  }();
  return &ports;
}

template <class T>
constexpr double default_rate_of() {
  if constexpr (requires { T::default_rate_hz; }) {
    return static_cast<double>(T::default_rate_hz);
  } else {
    return 0.0;
  }
}

template <class T>
void* create_component(void* context) {
  return static_cast<Component*>(new T(*static_cast<Context*>(context)));
}

inline void destroy_component(void* component) { delete static_cast<Component*>(component); }

template <class T>
constexpr compage_component_descriptor make_descriptor(const char* name, const char* summary) {
  static_assert(std::is_base_of_v<Component, T>, "a component derives from compage::Component");
  static_assert(std::is_constructible_v<T, Context&>, "a component is constructed from Context&");
  return compage_component_descriptor{COMPAGE_ABI_VERSION,
                                      sizeof(compage_component_descriptor),
                                      name,
                                      summary,
                                      std::is_base_of_v<PeriodicComponent, T> ? 1 : 0,
                                      default_rate_of<T>(),
                                      &schema_of<T>,
                                      &ports_of<T>,
                                      &create_component<T>,
                                      &destroy_component};
}

/// Registers a descriptor when the plugin is loaded (a static object of the plugin).
struct Registrar {
  explicit Registrar(const compage_component_descriptor* descriptor) {
    compage_register_component(descriptor);
  }
};

}  // namespace detail
}  // namespace compage

/// @brief Registers a component. Use once per component, at namespace scope in a .cpp file.
/// @param id     the component name, an identifier (letters, digits, `_`), as used in the .ini
/// @param Class  the component class (may be namespace-qualified)
/// @param summary one line shown by `compage list`
///
/// Exports the plain C symbol `compage_component_<id>`. Optional static members of Class:
/// `Schema parameters()` (the declared parameters), `Ports ports()` (the declared endpoints)
/// and `default_rate_hz` (periodic only).
#define COMPAGE_COMPONENT(id, Class, summary)                                               \
  extern "C" __attribute__((visibility("default")))                                        \
  const compage_component_descriptor compage_component_##id =                               \
      ::compage::detail::make_descriptor<Class>(#id, summary);                              \
  namespace {                                                                               \
  const ::compage::detail::Registrar compage_registrar_##id{&compage_component_##id};      \
  }
