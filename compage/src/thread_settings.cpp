#include "thread_settings.hpp"

#include <pthread.h>
#include <sched.h>
#include <sys/mman.h>
#include <sys/prctl.h>

#include <cerrno>
#include <cstring>
#include <mutex>

#include <fmt/format.h>

#include "compage/error.hpp"

namespace compage::detail {
namespace {

void report(bool strict, spdlog::logger& log, const std::string& message) {
  if (strict) throw Error(message + " (strict_realtime = true)");
  log.warn("{}; continuing without it (set strict_realtime = true to make this an error)", message);
}

std::string hint(int error) {
  return error == EPERM ? " (needs root, CAP_SYS_NICE / CAP_IPC_LOCK or an rtprio/memlock limit)" : "";
}

}  // namespace

void apply_thread_settings(const InstanceConfig& instance, spdlog::logger& log, bool strict) {
  const std::string thread_name = instance.name.substr(0, 15);
  pthread_setname_np(pthread_self(), thread_name.c_str());
  if (instance.period.count() > 0) {
    // Default timer slack (50 us) would add that much jitter to every periodic wake-up.
    prctl(PR_SET_TIMERSLACK, 1UL, 0UL, 0UL, 0UL);
  }
  if (!instance.thread.cpus.empty()) {
    cpu_set_t set;
    CPU_ZERO(&set);
    for (int cpu : instance.thread.cpus) CPU_SET(static_cast<std::size_t>(cpu), &set);
    if (const int rc = pthread_setaffinity_np(pthread_self(), sizeof set, &set); rc != 0) {
      report(strict, log, fmt::format("[{}] cannot set CPU affinity: {}{}", instance.name, std::strerror(rc), hint(rc)));
    }
  }
  if (instance.thread.policy != SchedPolicy::other) {
    sched_param param{};
    param.sched_priority = instance.thread.priority;
    const int policy = instance.thread.policy == SchedPolicy::fifo ? SCHED_FIFO : SCHED_RR;
    if (const int rc = pthread_setschedparam(pthread_self(), policy, &param); rc != 0) {
      report(strict, log,
             fmt::format("[{}] cannot set {} priority {}: {}{}", instance.name,
                         policy == SCHED_FIFO ? "SCHED_FIFO" : "SCHED_RR", instance.thread.priority,
                         std::strerror(rc), hint(rc)));
    }
  }
  if (instance.thread.mlock) {
    // mlockall is process-wide by nature: done once, whichever instance asks first.
    static std::once_flag once;
    static int mlock_error = 0;
    std::call_once(once, [] { mlock_error = mlockall(MCL_CURRENT | MCL_FUTURE) == 0 ? 0 : errno; });
    if (mlock_error != 0) {
      report(strict, log, fmt::format("[{}] cannot lock memory (mlockall): {}{}", instance.name,
                                      std::strerror(mlock_error), hint(mlock_error)));
    } else {
      // Touch the top of the stack now so the loop takes no page fault later.
      volatile char prefault[256 * 1024];
      for (std::size_t i = 0; i < sizeof prefault; i += 4096) prefault[i] = 0;
    }
  }
}

}  // namespace compage::detail
