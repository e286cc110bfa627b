// generator: publishes a numbered reading at a fixed rate, filled in place in a loaned slot.

#include <compage/component.hpp>

#include "reading.hpp"

namespace demo {

class Generator : public compage::PeriodicComponent {
 public:
  static constexpr double default_rate_hz = 10;
  static compage::Schema parameters() {
    using compage::Parameter;
    return {Parameter::real("start", 0.0, "first value"),
            Parameter::real("increment", 1.0, "added to the value at each reading"),
            Parameter::integer("count", 0, "readings to publish, then this instance is done; 0 = no limit").min(0)};
  }
  static compage::Ports ports() { return {compage::Port::publisher<Reading>("values", "the readings")}; }

  explicit Generator(compage::Context& ctx)
      : PeriodicComponent(ctx),
        out_(ctx.publisher<Reading>("values")),
        value_(param<double>("start")),
        increment_(param<double>("increment")),
        count_(param<std::uint64_t>("count")) {}

  void step() override {
    auto loan = out_.loan();
    if (!loan) {
      log().warn("no slot to publish reading {}: {}", index_, loan.error().message());
      return;
    }
    (*loan)->index = index_;
    (*loan)->created_ns = std::chrono::steady_clock::now().time_since_epoch().count();
    (*loan)->value = value_;
    (*loan)->hops = 0;
    if (auto published = out_.publish(std::move(*loan)); !published) {
      log().warn("reading {} not published: {}", index_, published.error().message());
    }
    value_ += increment_;
    if (++index_ == count_) {
      log().info("published {} readings", index_);
      context().request_stop();
    }
  }

 private:
  icom::Publisher<Reading> out_;
  double value_;
  double increment_;
  std::uint64_t count_;
  std::uint64_t index_ = 0;
};

}  // namespace demo

COMPAGE_COMPONENT(generator, demo::Generator, "publishes numbered readings at a fixed rate")
