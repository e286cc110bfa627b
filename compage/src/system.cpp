#include "compage/system.hpp"

#include <algorithm>
#include <cctype>
#include <atomic>
#include <condition_variable>
#include <mutex>
#include <thread>

#include <fmt/format.h>
#include <spdlog/sinks/stdout_color_sinks.h>

#include "compage/component.hpp"
#include "compage/error.hpp"
#include "instance_core.hpp"
#include "thread_settings.hpp"

namespace compage {

std::string icom_domain_name(std::string_view system) {
  std::string out;
  for (const char c : system) {
    out += std::isalnum(static_cast<unsigned char>(c)) != 0 || c == '.' || c == '_' || c == '-' ? c : '_';
  }
  return out.empty() ? std::string("compage") : out;
}

const char* to_string(InstanceState state) noexcept {
  switch (state) {
    case InstanceState::created: return "created";
    case InstanceState::running: return "running";
    case InstanceState::stopping: return "stopping";
    case InstanceState::stopped: return "stopped";
    case InstanceState::failed: return "failed";
  }
  return "?";
}

namespace {
using Clock = std::chrono::steady_clock;

// What this instance thread does (current_activity()); nullptr in every other thread.
thread_local const char* t_instance = nullptr;
thread_local const char* t_phase = nullptr;

std::string describe_exception(std::exception_ptr ep) {
  try {
    std::rethrow_exception(ep);
  } catch (const std::exception& e) {
    return e.what();
  } catch (...) {
    return "an exception that is not a std::exception";
  }
}

// Shared-memory segments are scoped by this name: keep what icom accepts.

spdlog::level::level_enum level_of(const std::string& name) {
  return name == "warn" ? spdlog::level::warn : spdlog::level::from_str(name);
}
}  // namespace

ThreadActivity current_activity() noexcept {
  return ThreadActivity{t_instance, t_phase};
}

struct System::Impl {
  // One instance and its thread. The manager and the thread hand over through `mutex`/`cv`:
  // the thread constructs, waits for `run` or `destroy`, runs, waits for `destroy`.
  struct Instance {
    Instance(const InstanceConfig& config, const SystemConfig& system, icom::Domain& domain,
             std::shared_ptr<spdlog::logger> logger, std::function<void()> system_stop)
        : core(config, system, domain, std::move(logger), std::move(system_stop)), context(core) {}
    enum class Command { none, run, destroy };
    detail::InstanceCore core;
    Context context;
    std::thread thread;
    std::mutex mutex;
    std::condition_variable cv;
    Command command = Command::none;
    bool construct_done = false;
    bool loop_done = false;
    bool destroyed = false;
    std::string error;
    void* component = nullptr;
    std::atomic<InstanceState> state{InstanceState::created};

    const InstanceConfig& config() const { return core.config(); }
  };

  SystemConfig config;
  std::unique_ptr<icom::Domain> domain;  // outlives every instance (declared before them)
  spdlog::sink_ptr sink;
  std::shared_ptr<spdlog::logger> log;
  std::vector<std::unique_ptr<Instance>> instances;

  std::mutex mutex;  // guards the flags below
  std::condition_variable cv;
  bool started = false;
  bool stop_requested = false;
  std::string system_stop_by;  // the instance that called request_system_stop() first
  bool failure_stop = false;
  bool stopped = false;
  std::size_t loops_running = 0;
  Clock::time_point started_at;
  StopReport report;

  void request_stop() noexcept {
    {
      const std::scoped_lock lock(mutex);
      stop_requested = true;
    }
    cv.notify_all();
    for (auto& instance : instances) instance->core.request_stop();
    domain->shutdown();  // wakes every loop blocked in a receive or a blocking publish
  }

  void thread_main(Instance& inst) {
    const auto* descriptor = inst.config().info->descriptor;
    std::string error;
    void* component = nullptr;
    t_instance = inst.config().name.c_str();  // lives as long as the Instance, past this thread
    t_phase = "constructor";
    try {
      detail::apply_thread_settings(inst.config(), inst.core.log(), config.strict_realtime);
      component = descriptor->create(&inst.context);
    } catch (...) {
      error = describe_exception(std::current_exception());
    }
    t_phase = nullptr;
    {
      const std::scoped_lock lock(inst.mutex);
      inst.construct_done = true;
      inst.component = component;
      if (component == nullptr) {
        inst.error = error.empty() ? "the factory returned no component" : error;
        inst.state = InstanceState::failed;
      }
    }
    inst.cv.notify_all();
    if (component == nullptr) return;

    Instance::Command command;
    {
      std::unique_lock lock(inst.mutex);
      inst.cv.wait(lock, [&] { return inst.command != Instance::Command::none; });
      command = inst.command;
    }
    if (command == Instance::Command::run) {
      t_phase = "loop";
      run_loop(inst, static_cast<Component*>(component));
      t_phase = nullptr;
      std::unique_lock lock(inst.mutex);
      inst.cv.wait(lock, [&] { return inst.command == Instance::Command::destroy; });
    }
    t_phase = "destructor";
    descriptor->destroy(component);
    t_phase = nullptr;
    {
      const std::scoped_lock lock(inst.mutex);
      inst.destroyed = true;
      if (inst.state != InstanceState::failed) inst.state = InstanceState::stopped;
    }
    inst.cv.notify_all();
  }

  void run_loop(Instance& inst, Component* component) {
    bool failed = false;
    std::string error;
    try {
      component->run();
    } catch (...) {
      failed = true;
      error = describe_exception(std::current_exception());
    }
    const bool stop_system = failed && inst.config().on_failure == FailurePolicy::stop;
    if (failed) {
      inst.core.log().error("failed in its loop: {}{}", error,
                            stop_system ? "; stopping the system (on_failure = stop)"
                                        : "; the others continue (on_failure = continue)");
    }
    {
      const std::scoped_lock lock(inst.mutex);
      inst.loop_done = true;
      if (failed) {
        inst.error = error;
        inst.state = InstanceState::failed;
      } else {
        inst.state = InstanceState::stopping;
      }
    }
    inst.cv.notify_all();
    {
      const std::scoped_lock lock(mutex);
      --loops_running;
      if (stop_system) failure_stop = true;
    }
    cv.notify_all();
    if (stop_system) request_stop();
  }

  // Destroys instances [0, count) in reverse order, each waiting at most until `deadline`.
  // Instances whose loop never ended (`ended[i]` false) are abandoned instead.
  void destroy_reverse(std::size_t count, Clock::time_point deadline, const std::vector<bool>* ended = nullptr) {
    for (std::size_t i = count; i-- > 0;) {
      Instance& inst = *instances[i];
      if (ended != nullptr && !(*ended)[i]) {
        abandon(inst);
        continue;
      }
      bool has_component = false;
      {
        const std::scoped_lock lock(inst.mutex);
        has_component = inst.component != nullptr;
        inst.command = Instance::Command::destroy;
      }
      inst.cv.notify_all();
      if (has_component) {
        std::unique_lock lock(inst.mutex);
        if (!inst.cv.wait_until(lock, deadline, [&] { return inst.destroyed; })) {
          lock.unlock();
          inst.core.log().error("its destructor did not return within the stop timeout");
          report.not_stopped.push_back(inst.config().name);
          abandon(inst);
          continue;
        }
      }
      if (inst.thread.joinable()) inst.thread.join();
    }
  }

  // A thread that does not finish cannot be cancelled safely: it is left running, and the
  // System keeps all its state alive (~System leaks it) so the thread never touches freed memory.
  void abandon(Instance& inst) {
    if (inst.thread.joinable()) inst.thread.detach();
    abandoned = true;
  }
  bool abandoned = false;
};

System::System(SystemConfig config, spdlog::sink_ptr sink) : impl_(std::make_unique<Impl>()) {
  impl_->config = std::move(config);
  impl_->sink = sink ? std::move(sink) : std::make_shared<spdlog::sinks::stderr_color_sink_mt>();
  impl_->log = std::make_shared<spdlog::logger>(impl_->config.name, impl_->sink);
  impl_->log->set_level(level_of(impl_->config.log_level));
  impl_->log->flush_on(spdlog::level::warn);
  // `auto` is resolved per topic by the Validator; the Domain's own default only serves
  // topics without options. The [dds] section decides how `dds` topics reach other hosts.
  impl_->domain = std::make_unique<icom::Domain>(icom_domain_name(impl_->config.name), icom::Transport::shm,
                                                 impl_->config.dds);
  for (const auto& instance : impl_->config.instances) {
    auto logger = std::make_shared<spdlog::logger>(instance.name, impl_->sink);
    logger->set_level(level_of(instance.log_level));
    logger->flush_on(spdlog::level::warn);
    impl_->instances.push_back(std::make_unique<Impl::Instance>(instance, impl_->config, *impl_->domain,
                                                                std::move(logger),
                                                                [impl = impl_.get(), name = instance.name] {
                                                                  {
                                                                    const std::scoped_lock lock(impl->mutex);
                                                                    if (impl->system_stop_by.empty())
                                                                      impl->system_stop_by = name;
                                                                  }
                                                                  impl->request_stop();
                                                                }));
  }
}

System::~System() {
  stop();
  if (impl_->abandoned) (void)impl_.release();  // see Impl::abandon
}

const SystemConfig& System::config() const noexcept { return impl_->config; }

void System::start() {
  auto& impl = *impl_;
  {
    const std::scoped_lock lock(impl.mutex);
    if (impl.started || impl.stopped) throw Error("system '" + impl.config.name + "' was already started");
    impl.started = true;
  }
  // Construct in file order, one at a time, each in its own thread.
  for (std::size_t i = 0; i < impl.instances.size(); ++i) {
    auto& inst = *impl.instances[i];
    inst.thread = std::thread([&impl, &inst] { impl.thread_main(inst); });
    std::unique_lock lock(inst.mutex);
    inst.cv.wait(lock, [&] { return inst.construct_done; });
    if (inst.component == nullptr) {
      const std::string error = inst.error;
      lock.unlock();
      inst.thread.join();
      inst.core.log().error("failed to initialise: {}", error);
      impl.destroy_reverse(i, Clock::now() + impl.config.stop_timeout);
      {
        const std::scoped_lock system_lock(impl.mutex);
        impl.stopped = true;
      }
      throw Error(fmt::format("{}: instance '{}' ({}) failed to initialise: {}; no loop was started",
                              inst.config().origin.describe(), inst.config().name, inst.config().component, error));
    }
  }
  {
    const std::scoped_lock lock(impl.mutex);
    impl.loops_running = impl.instances.size();
    impl.started_at = Clock::now();
  }
  for (auto& inst : impl.instances) {
    {
      const std::scoped_lock lock(inst->mutex);
      inst->command = Impl::Instance::Command::run;
      inst->state = InstanceState::running;
    }
    inst->cv.notify_all();
  }
  impl.log->info("started {} instance{}", impl.instances.size(), impl.instances.size() == 1 ? "" : "s");
}

void System::request_stop() noexcept { impl_->request_stop(); }

std::string System::system_stop_requested_by() const {
  const std::scoped_lock lock(impl_->mutex);
  return impl_->system_stop_by;
}

bool System::wait_for(Duration timeout) {
  auto& impl = *impl_;
  std::unique_lock lock(impl.mutex);
  if (!impl.started) return true;
  auto until = Clock::now() + timeout;
  const bool timed = impl.config.duration.count() > 0;
  const auto end_of_run = impl.started_at + impl.config.duration;
  if (timed) until = std::min(until, end_of_run);
  const auto done = [&] {
    return impl.stop_requested || impl.failure_stop || impl.loops_running == 0 || impl.stopped ||
           (timed && Clock::now() >= end_of_run);
  };
  impl.cv.wait_until(lock, until, done);
  return done();
}

void System::wait() {
  while (!wait_for(std::chrono::hours(1))) {
  }
}

StopReport System::stop() {
  auto& impl = *impl_;
  {
    const std::scoped_lock lock(impl.mutex);
    if (impl.stopped || !impl.started) {
      impl.stopped = true;
      return impl.report;
    }
    impl.stopped = true;
  }
  for (auto& inst : impl.instances) {
    InstanceState expected = InstanceState::running;
    inst->state.compare_exchange_strong(expected, InstanceState::stopping);
  }
  impl.request_stop();

  // Every loop gets the stop timeout to end, all at once; then destructors run in reverse
  // start order, together within a second stop timeout.
  const auto loop_deadline = Clock::now() + impl.config.stop_timeout;
  std::vector<bool> ended(impl.instances.size(), true);
  for (std::size_t i = 0; i < impl.instances.size(); ++i) {
    auto& inst = *impl.instances[i];
    std::unique_lock lock(inst.mutex);
    ended[i] = inst.cv.wait_until(lock, loop_deadline, [&] { return inst.loop_done; });
  }
  for (std::size_t i = 0; i < impl.instances.size(); ++i) {
    if (ended[i]) continue;
    impl.instances[i]->core.log().error("did not stop within {} ms: its loop ignores the stop request",
                                        std::chrono::duration_cast<std::chrono::milliseconds>(impl.config.stop_timeout).count());
    impl.report.not_stopped.push_back(impl.instances[i]->config().name);
  }
  impl.destroy_reverse(impl.instances.size(), Clock::now() + impl.config.stop_timeout, &ended);
  for (const auto& inst : impl.instances) {
    if (inst->state == InstanceState::failed) impl.report.failed.push_back(inst->config().name);
  }
  if (impl.config.print_statistics) {
    for (const auto& inst : impl.instances) {
      const auto stats = inst->core.recorder().snapshot();
      if (stats.iterations > 0) impl.log->info("{}: {}", inst->config().name, format_statistics(stats));
    }
  }
  impl.log->info("stopped{}", impl.report.clean() ? "" : " with problems");
  impl.log->flush();
  return impl.report;
}

std::vector<InstanceStatus> System::status() const {
  std::vector<InstanceStatus> out;
  for (const auto& inst : impl_->instances) {
    InstanceStatus s;
    s.name = inst->config().name;
    s.component = inst->config().component;
    s.state = inst->state;
    {
      const std::scoped_lock lock(inst->mutex);
      s.error = inst->error;
    }
    s.statistics = inst->core.recorder().snapshot();
    for (const auto& tracked : inst->core.tracked_ports()) {
      PortStatus port;
      port.port = tracked.port;
      port.kind = tracked.kind;
      port.topic = tracked.monitor.options().name;
      port.transport = tracked.monitor.options().transport;
      port.open = tracked.monitor.alive();
      port.statistics = tracked.monitor.statistics();
      s.ports.push_back(std::move(port));
    }
    out.push_back(std::move(s));
  }
  return out;
}

InstanceStatus System::status(std::string_view instance) const {
  for (auto& s : status()) {
    if (s.name == instance) return s;
  }
  throw Error(fmt::format("system '{}' has no instance '{}'", impl_->config.name, instance));
}

}  // namespace compage
