// A second good test plugin, so a scan loads several files.
#include "compage/component.hpp"

namespace {
// Periodic with a default rate: needs no rate_hz in the .ini.
class Ticker : public compage::PeriodicComponent {
 public:
  static constexpr double default_rate_hz = 50;
  using PeriodicComponent::PeriodicComponent;
  void step() override {}
};
}  // namespace

COMPAGE_COMPONENT(test_ticker, Ticker, "periodic, with a default rate of 50 Hz")
