// relay: receives readings, scales them, publishes them on.

#include <compage/component.hpp>

#include "reading.hpp"

namespace demo {

class Relay : public compage::Component {
 public:
  static compage::Schema parameters() {
    using compage::Parameter;
    return {Parameter::real("gain", 1.0, "value out = gain * value in + offset"),
            Parameter::real("offset", 0.0, "value out = gain * value in + offset")};
  }
  static compage::Ports ports() {
    return {compage::Port::subscriber<Reading>("input", "readings to transform"),
            compage::Port::publisher<Reading>("output", "transformed readings")};
  }

  explicit Relay(compage::Context& ctx)
      : Component(ctx),
        in_(ctx.subscriber<Reading>("input")),
        out_(ctx.publisher<Reading>("output")),
        gain_(param<double>("gain")),
        offset_(param<double>("offset")) {}

  void run() override {
    while (!stop_requested()) {
      auto sample = in_.receive(std::chrono::milliseconds(200));
      if (!sample) continue;  // timeout, or stopped: the loop condition decides
      auto iteration = context().measure_iteration();
      auto loan = out_.loan();
      if (!loan) {
        log().warn("dropping reading {}: {}", (*sample)->index, loan.error().message());
        continue;
      }
      **loan = **sample;
      (*loan)->value = gain_ * (*sample)->value + offset_;
      ++(*loan)->hops;
      (void)out_.publish(std::move(*loan));
    }
  }

 private:
  icom::Subscriber<Reading> in_;
  icom::Publisher<Reading> out_;
  double gain_;
  double offset_;
};

}  // namespace demo

COMPAGE_COMPONENT(relay, demo::Relay, "receives readings, scales them, publishes them on")
