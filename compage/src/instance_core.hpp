#pragma once
// What a Context refers to: the state compage keeps for one instance (private).

#include <atomic>
#include <chrono>
#include <functional>
#include <memory>
#include <mutex>
#include <stop_token>
#include <string>
#include <vector>

#include <spdlog/logger.h>
#include <icom/domain.hpp>
#include <icom/internal/futex.hpp>

#include "compage/config.hpp"
#include "compage/statistics.hpp"

namespace compage::detail {

class InstanceCore {
 public:
  InstanceCore(const InstanceConfig& config, const SystemConfig& system, icom::Domain& domain,
               std::shared_ptr<spdlog::logger> logger, std::function<void()> on_system_stop)
      : config_(config),
        system_(system),
        domain_(domain),
        logger_(std::move(logger)),
        recorder_(config.period),
        on_system_stop_(std::move(on_system_stop)),
        wake_on_stop_(stop_.get_token(), [this] {
          stop_word_.store(1, std::memory_order_release);
          icom::internal::futex_wake(stop_word_, icom::internal::FutexScope::process);
        }) {}

  const SystemConfig& system() const noexcept { return system_; }
  icom::Domain& domain() const noexcept { return domain_; }

  const InstanceConfig& config() const noexcept { return config_; }
  spdlog::logger& log() const noexcept { return *logger_; }
  const std::shared_ptr<spdlog::logger>& logger() const noexcept { return logger_; }
  std::stop_token token() const noexcept { return stop_.get_token(); }
  void request_stop() noexcept { stop_.request_stop(); }
  void request_system_stop() noexcept {
    if (on_system_stop_) on_system_stop_();
  }
  LoopRecorder& recorder() noexcept { return recorder_; }

  // The endpoints the instance opened, for its status (any thread).
  struct TrackedPort {
    std::string port;
    PortKind kind;
    icom::EndpointMonitor monitor;
  };
  void track(TrackedPort port) {
    const std::scoped_lock lock(ports_mutex_);
    ports_.push_back(std::move(port));
  }
  std::vector<TrackedPort> tracked_ports() const {
    const std::scoped_lock lock(ports_mutex_);
    return ports_;
  }

  // Sleeps until the deadline or a stop request; true if the deadline was reached.
  // One futex wait with an absolute CLOCK_MONOTONIC deadline (what clock_nanosleep would do,
  // so periodic loops keep its precision), woken at once by a stop request.
  bool sleep_until(std::chrono::steady_clock::time_point deadline) {
    while (stop_word_.load(std::memory_order_acquire) == 0) {
      if (std::chrono::steady_clock::now() >= deadline) return true;
      icom::internal::futex_wait_until(stop_word_, 0, deadline, icom::internal::FutexScope::process);
    }
    return false;
  }

 private:
  const InstanceConfig& config_;
  const SystemConfig& system_;
  icom::Domain& domain_;
  std::shared_ptr<spdlog::logger> logger_;
  std::stop_source stop_;
  LoopRecorder recorder_;
  std::function<void()> on_system_stop_;
  std::atomic<std::uint32_t> stop_word_{0};  // 1 once stop is requested; futex word
  mutable std::mutex ports_mutex_;
  std::vector<TrackedPort> ports_;
  std::stop_callback<std::function<void()>> wake_on_stop_;
};

}  // namespace compage::detail
