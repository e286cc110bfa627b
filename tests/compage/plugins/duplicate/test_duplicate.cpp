// Registers `test_counter`, which the good test plugin registers too.
#include "compage/component.hpp"

namespace {
class AnotherCounter : public compage::PeriodicComponent {
 public:
  static constexpr double default_rate_hz = 10;
  using PeriodicComponent::PeriodicComponent;
  void step() override {}
};
}  // namespace

COMPAGE_COMPONENT(test_counter, AnotherCounter, "a second component named test_counter")
