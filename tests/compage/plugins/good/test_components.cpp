// Components used by the compage tests: one plugin holding several of them.
//
// Every component that takes an `event_file` records "<event> <instance> ..." lines there
// (see test_events.hpp): construct, run, destruct, and a few specific ones.

#include <chrono>
#include <cstdint>
#include <stdexcept>
#include <string>

#include <fmt/format.h>

#include "../test_events.hpp"
#include "compage/component.hpp"

namespace {

using compage::Parameter;
using compage::Schema;
using namespace std::chrono_literals;

Parameter event_file_parameter() {
  return Parameter::string("event_file", "", "file the test reads this instance's events from");
}

// Records construct/destruct with the thread they ran in.
class Recorded {
 public:
  Recorded(compage::Context& ctx, std::string path) : ctx_(ctx), path_(std::move(path)) {
    event("construct", fmt::format("replica={}/{} tid={} thread={}", ctx.replica(), ctx.replicas(),
                                   compage_test::current_tid(), compage_test::current_thread_name()));
  }
  ~Recorded() { event("destruct", fmt::format("tid={}", compage_test::current_tid())); }
  Recorded(const Recorded&) = delete;
  Recorded& operator=(const Recorded&) = delete;
  void event(const std::string& what, const std::string& detail = "") const {
    compage_test::record_event(path_, what + " " + ctx_.instance_name() + (detail.empty() ? "" : " " + detail));
  }

 private:
  compage::Context& ctx_;
  std::string path_;
};

// Periodic; counts its steps. Can end its own loop or the whole system after N steps.
class Counter : public compage::PeriodicComponent {
 public:
  static Schema parameters() {
    return {event_file_parameter(),
            Parameter::integer("stop_after", 0, "end this instance's loop after N steps (0 = never)").min(0),
            Parameter::integer("system_stop_after", 0, "ask the whole system to stop after N steps (0 = never)")
                .min(0)};
  }
  explicit Counter(compage::Context& ctx)
      : PeriodicComponent(ctx),
        recorded_(ctx, param<std::string>("event_file")),
        stop_after_(param<std::int64_t>("stop_after")),
        system_stop_after_(param<std::int64_t>("system_stop_after")) {}
  ~Counter() override { recorded_.event("steps", "count=" + std::to_string(steps_)); }
  void step() override {
    if (steps_ == 0) recorded_.event("run", fmt::format("tid={}", compage_test::current_tid()));
    ++steps_;
    if (stop_after_ > 0 && steps_ >= stop_after_) context().request_stop();
    if (system_stop_after_ > 0 && steps_ >= system_stop_after_) context().request_system_stop();
  }

 private:
  Recorded recorded_;
  std::int64_t stop_after_;
  std::int64_t system_stop_after_;
  std::int64_t steps_ = 0;
};

// Free-running; works in 1 ms slices until asked to stop, or for `iterations` slices.
class Worker : public compage::Component {
 public:
  static Schema parameters() {
    return {event_file_parameter(),
            Parameter::integer("iterations", 0, "return from run() after this many slices (0 = until stopped)").min(0)};
  }
  explicit Worker(compage::Context& ctx)
      : Component(ctx), recorded_(ctx, param<std::string>("event_file")), iterations_(param<std::int64_t>("iterations")) {}
  void run() override {
    recorded_.event("run", fmt::format("tid={} thread={}", compage_test::current_tid(), compage_test::current_thread_name()));
    std::int64_t done = 0;
    while (!stop_requested() && (iterations_ == 0 || done < iterations_)) {
      const auto iteration = context().measure_iteration();
      context().sleep_for(1ms);
      ++done;
    }
    recorded_.event("loop-end", stop_requested() ? "stop-requested" : "finished");
  }

 private:
  Recorded recorded_;
  std::int64_t iterations_;
};

// Its constructor throws: initialisation fails.
class ThrowingConstructor : public compage::Component {
 public:
  static Schema parameters() {
    return {event_file_parameter(), Parameter::string("message", "refusing to start", "what the exception says")};
  }
  explicit ThrowingConstructor(compage::Context& ctx) : Component(ctx) {
    compage_test::record_event(param<std::string>("event_file"), "construct-attempt " + ctx.instance_name());
    throw std::runtime_error(param<std::string>("message"));
  }
  void run() override { compage_test::record_event(param<std::string>("event_file"), "run " + name()); }
};

// Its loop throws after `after` iterations (periodic, so it has statistics).
class ThrowingLoop : public compage::PeriodicComponent {
 public:
  static constexpr double default_rate_hz = 200;
  static Schema parameters() {
    return {event_file_parameter(), Parameter::integer("after", 3, "throw in this iteration").min(1)};
  }
  explicit ThrowingLoop(compage::Context& ctx)
      : PeriodicComponent(ctx), recorded_(ctx, param<std::string>("event_file")), after_(param<std::int64_t>("after")) {}
  void step() override {
    if (++steps_ >= after_) throw std::runtime_error(fmt::format("step {} went wrong", steps_));
  }

 private:
  Recorded recorded_;
  std::int64_t after_;
  std::int64_t steps_ = 0;
};

// Ignores the stop request: a busy loop that never looks at it, bounded by `busy_for` so the
// test process can still end cleanly.
class Stubborn : public compage::Component {
 public:
  static Schema parameters() {
    return {event_file_parameter(),
            Parameter::duration("busy_for", 1500ms, "how long the loop runs, whatever is asked").range(0, 60)};
  }
  explicit Stubborn(compage::Context& ctx)
      : Component(ctx), recorded_(ctx, param<std::string>("event_file")), busy_for_(param<compage::Duration>("busy_for")) {}
  void run() override {
    recorded_.event("run");
    const auto end = std::chrono::steady_clock::now() + busy_for_;
    volatile std::uint64_t spins = 0;
    while (std::chrono::steady_clock::now() < end) spins = spins + 1;
    recorded_.event("loop-end", "busy-loop-over");
  }

 private:
  Recorded recorded_;
  compage::Duration busy_for_;
};

// Free-running; waits for the stop request. Records construct, run and destruct.
class Recorder : public compage::Component {
 public:
  static Schema parameters() { return {event_file_parameter().required()}; }
  explicit Recorder(compage::Context& ctx) : Component(ctx), recorded_(ctx, param<std::string>("event_file")) {}
  void run() override {
    recorded_.event("run", fmt::format("tid={} thread={}", compage_test::current_tid(), compage_test::current_thread_name()));
    while (context().sleep_for(1s)) {
    }
  }

 private:
  Recorded recorded_;
};

// Declares a parameter of every type, with ranges, choices and a required one; its loop
// writes the values it got and returns.
class AllTypes : public compage::Component {
 public:
  static Schema parameters() {
    return {
        event_file_parameter(),
        Parameter::boolean("flag", false, "a boolean"),
        Parameter::integer("count", 5, "an integer in a range").range(0, 100),
        Parameter::integer("offset", -3, "an integer without bounds"),
        Parameter::real("gain", 0.5, "a real in a range").range(-1, 1),
        Parameter::string("mode", "fast", "a string with choices").choices({"fast", "exact", "lazy"}),
        Parameter::string("label", "hello world", "a free string"),
        Parameter::duration("timeout", 250ms, "a duration in a range").range(0.001, 10),
        Parameter::integers("ids", {1, 2, 3}, "an integer list in a range").range(0, 1000),
        Parameter::reals("weights", {0.25, 1.5}, "a real list"),
        Parameter::strings("tags", {"a", "b"}, "a string list with choices").choices({"a", "b", "c"}),
        Parameter::string("device", "/dev/null", "a required string").required(),
        Parameter::string("note", "", "a parameter whose description is long, as real components often have: it "
                                      "explains what the value means, which values make sense, what happens at "
                                      "the limits and how it interacts with the other parameters"),
    };
  }
  explicit AllTypes(compage::Context& ctx) : Component(ctx) {}
  void run() override {
    const std::string path = param<std::string>("event_file");
    for (const auto& [key, value] : context().parameters().values()) {
      if (key != "event_file") compage_test::record_event(path, "param " + key + "=" + compage::format_value(value));
    }
  }
};

}  // namespace

COMPAGE_COMPONENT(test_counter, Counter, "periodic counter; can stop itself or the system")
COMPAGE_COMPONENT(test_worker, Worker, "free-running worker that honours stop")
COMPAGE_COMPONENT(test_throwing_constructor, ThrowingConstructor, "its constructor throws")
COMPAGE_COMPONENT(test_throwing_loop, ThrowingLoop, "its loop throws after N iterations")
COMPAGE_COMPONENT(test_stubborn, Stubborn, "busy loop that ignores the stop request")
COMPAGE_COMPONENT(test_recorder, Recorder, "records construct, run and destruct events")
COMPAGE_COMPONENT(test_all_types, AllTypes, "declares a parameter of every type")
