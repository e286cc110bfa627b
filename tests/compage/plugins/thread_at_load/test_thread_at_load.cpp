// A plugin that starts a thread while it is loaded, as a math library's thread pool does
// (OpenBLAS, which OpenCV pulls in, starts its pool when the stereo plugin is dlopen'ed). That
// thread exists before compage's signal waiter: a stop signal must still reach the waiter and
// stop the system in order, not kill the process through this thread's default action.
#include <unistd.h>

#include <thread>

#include "compage/component.hpp"

namespace {
const bool pool_started = [] {
  std::thread([] {
    for (;;) pause();  // like a pool's idle worker: any signal not blocked here is delivered here
  }).detach();
  return true;
}();

class Idle : public compage::PeriodicComponent {
 public:
  static constexpr double default_rate_hz = 100;
  using PeriodicComponent::PeriodicComponent;
  void step() override { (void)pool_started; }
};
}  // namespace

COMPAGE_COMPONENT(test_idle_with_pool, Idle, "periodic, idle; its plugin starts a thread when it is loaded")
