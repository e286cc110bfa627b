#pragma once
// What a Context refers to: the state compage keeps for one instance (private).

#include <condition_variable>
#include <functional>
#include <memory>
#include <mutex>
#include <stop_token>

#include <icom/domain.hpp>
#include <spdlog/logger.h>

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
        on_system_stop_(std::move(on_system_stop)) {}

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

  // Sleeps until the deadline or a stop request; true if the deadline was reached.
  bool sleep_until(std::chrono::steady_clock::time_point deadline) {
    std::unique_lock lock(sleep_mutex_);
    const std::stop_token token = stop_.get_token();
    sleep_cv_.wait_until(lock, token, deadline, [] { return false; });
    return !token.stop_requested();
  }

 private:
  const InstanceConfig& config_;
  const SystemConfig& system_;
  icom::Domain& domain_;
  std::shared_ptr<spdlog::logger> logger_;
  std::stop_source stop_;
  LoopRecorder recorder_;
  std::function<void()> on_system_stop_;
  std::mutex sleep_mutex_;
  std::condition_variable_any sleep_cv_;
};

}  // namespace compage::detail
