// sink: receives readings and reports what flowed: how many, how many were lost, latency.

#include <compage/component.hpp>

#include "reading.hpp"

namespace demo {

class Sink : public compage::Component {
 public:
  static compage::Schema parameters() {
    using compage::Parameter;
    return {Parameter::integer("expect", 0, "stop the system after this many readings; 0 = no limit").min(0),
            Parameter::boolean("print", true, "log every reading (else only the summary)"),
            Parameter::duration("report_every", std::chrono::seconds(1), "period of the summary line").min(0.001)};
  }
  static compage::Ports ports() { return {compage::Port::subscriber<Reading>("input", "readings to report")}; }

  explicit Sink(compage::Context& ctx)
      : Component(ctx),
        in_(ctx.subscriber<Reading>("input")),
        expect_(param<std::uint64_t>("expect")),
        print_(param<bool>("print")),
        report_every_(param<std::chrono::nanoseconds>("report_every")) {}

  ~Sink() override { report("total"); }

  void run() override {
    auto next_report = std::chrono::steady_clock::now() + report_every_;
    while (!stop_requested()) {
      auto sample = in_.receive(std::chrono::milliseconds(100));
      if (sample) take(**sample);
      if (std::chrono::steady_clock::now() >= next_report) {
        report("so far");
        next_report += report_every_;
      }
      if (expect_ != 0 && received_ >= expect_) {
        log().info("received the {} readings expected: stopping the system", expect_);
        context().request_system_stop();
        break;
      }
    }
  }

 private:
  void take(const Reading& r) {
    const auto now = std::chrono::steady_clock::now().time_since_epoch().count();
    latency_.add(now - r.created_ns);
    if (received_ > 0 && r.index > last_index_ + 1) lost_ += r.index - last_index_ - 1;
    last_index_ = r.index;
    ++received_;
    if (print_) log().info("reading {} value {} after {} hop{}", r.index, r.value, r.hops, r.hops == 1 ? "" : "s");
  }

  void report(const char* label) {
    if (received_ == 0) {
      log().info("{}: no readings received", label);
      return;
    }
    const auto latency = latency_.summary();
    log().info("{}: {} readings received, {} lost, latency p50 {:.1f} us, p99 {:.1f} us, max {:.1f} us", label,
               received_, lost_, latency.p50_ns / 1e3, latency.p99_ns / 1e3, latency.max_ns / 1e3);
  }

  icom::Subscriber<Reading> in_;
  std::uint64_t expect_;
  bool print_;
  std::chrono::nanoseconds report_every_;
  std::uint64_t received_ = 0;
  std::uint64_t last_index_ = 0;
  std::uint64_t lost_ = 0;
  compage::DurationHistogram latency_;  // allocation-free, whatever the run time
};

}  // namespace demo

COMPAGE_COMPONENT(sink, demo::Sink, "receives readings and reports how many arrived, were lost, and how late")
