// Components with declared ports, for the wiring tests: PUB-SUB, PUSH-PULL and REQ-REP through
// compage's Context, and a second message type to provoke type mismatches.

#include <compage/component.hpp>

#include <csignal>
#include <cstdlib>
#include <stdexcept>

#include "../test_events.hpp"

namespace ports_test {

struct Number {
  std::int64_t value = 0;
};
struct Text {
  char text[32] = {};
};
struct AddRequest {
  std::int64_t a = 0;
  std::int64_t b = 0;
};
struct AddReply {
  std::int64_t sum = 0;
};

}  // namespace ports_test

ICOM_MESSAGE(ports_test::Number, "ports_test::Number");
ICOM_MESSAGE(ports_test::Text, "ports_test::Text");
ICOM_MESSAGE(ports_test::AddRequest, "ports_test::AddRequest");
ICOM_MESSAGE(ports_test::AddReply, "ports_test::AddReply");

namespace ports_test {

using compage::Parameter;
using compage::Port;

compage::Schema event_and_count() {
  return {Parameter::string("event_file", "", "where to record events"),
          Parameter::integer("count", 0, "messages to send, then done; 0 = no limit").min(0)};
}

class NumberSource : public compage::PeriodicComponent {
 public:
  static constexpr double default_rate_hz = 200;
  static compage::Schema parameters() { return event_and_count(); }
  static compage::Ports ports() { return {Port::publisher<Number>("out")}; }
  explicit NumberSource(compage::Context& ctx)
      : PeriodicComponent(ctx), out_(ctx.publisher<Number>("out")), count_(param<std::int64_t>("count")) {}
  void step() override {
    (void)out_.publish(Number{next_++});
    if (count_ != 0 && next_ >= count_) context().request_stop();
  }

 private:
  icom::Publisher<Number> out_;
  std::int64_t count_;
  std::int64_t next_ = 0;
};

class TextSink : public compage::Component {
 public:
  static compage::Ports ports() { return {Port::subscriber<Text>("in")}; }
  explicit TextSink(compage::Context& ctx) : Component(ctx), in_(ctx.subscriber<Text>("in")) {}
  void run() override {
    while (!stop_requested()) (void)in_.receive(std::chrono::milliseconds(50));
  }

 private:
  icom::Subscriber<Text> in_;
};

class NumberSink : public compage::Component {
 public:
  static compage::Schema parameters() { return event_and_count(); }
  static compage::Ports ports() { return {Port::subscriber<Number>("in")}; }
  explicit NumberSink(compage::Context& ctx)
      : Component(ctx), in_(ctx.subscriber<Number>("in")), file_(param<std::string>("event_file")) {}
  void run() override {
    while (!stop_requested()) {
      auto sample = in_.receive(std::chrono::milliseconds(50));
      if (sample) compage_test::record_event(file_, "got " + name() + " " + std::to_string((*sample)->value));
    }
  }

 private:
  icom::Subscriber<Number> in_;
  std::string file_;
};

class NumberPusher : public compage::PeriodicComponent {
 public:
  static constexpr double default_rate_hz = 500;
  static compage::Schema parameters() { return event_and_count(); }
  static compage::Ports ports() { return {Port::pusher<Number>("out")}; }
  explicit NumberPusher(compage::Context& ctx)
      : PeriodicComponent(ctx), out_(ctx.pusher<Number>("out")), count_(param<std::int64_t>("count")) {}
  void step() override {
    if (out_.publish(Number{next_})) ++next_;
    if (count_ != 0 && next_ >= count_) context().request_stop();
  }

 private:
  icom::Pusher<Number> out_;
  std::int64_t count_;
  std::int64_t next_ = 0;
};

class NumberPuller : public compage::Component {
 public:
  static compage::Schema parameters() { return event_and_count(); }
  static compage::Ports ports() { return {Port::puller<Number>("in")}; }
  explicit NumberPuller(compage::Context& ctx)
      : Component(ctx), in_(ctx.puller<Number>("in")), file_(param<std::string>("event_file")) {}
  void run() override {
    while (!stop_requested()) {
      auto sample = in_.receive(std::chrono::milliseconds(50));
      if (sample) compage_test::record_event(file_, "pulled " + name() + " " + std::to_string((*sample)->value));
    }
  }

 private:
  icom::Puller<Number> in_;
  std::string file_;
};

class AdderServer : public compage::Component {
 public:
  static compage::Ports ports() { return {Port::replier<AddRequest, AddReply>("service")}; }
  explicit AdderServer(compage::Context& ctx) : Component(ctx), service_(ctx.replier<AddRequest, AddReply>("service")) {}
  void run() override {
    while (!stop_requested()) {
      (void)service_.serve([](const AddRequest& request) { return AddReply{request.a + request.b}; },
                           std::chrono::milliseconds(50));
    }
  }

 private:
  icom::Replier<AddRequest, AddReply> service_;
};

class AdderClient : public compage::PeriodicComponent {
 public:
  static constexpr double default_rate_hz = 200;
  static compage::Schema parameters() { return event_and_count(); }
  static compage::Ports ports() { return {Port::requester<AddRequest, AddReply>("service")}; }
  explicit AdderClient(compage::Context& ctx)
      : PeriodicComponent(ctx),
        service_(ctx.requester<AddRequest, AddReply>("service")),
        file_(param<std::string>("event_file")),
        count_(param<std::int64_t>("count")) {}
  void step() override {
    const AddRequest request{sent_, 1000};
    auto reply = service_.request(request, std::chrono::seconds(2));
    const bool right = reply && (*reply)->sum == request.a + request.b;
    const std::string why = !reply ? reply.error().message()
                                   : right ? std::string() : "sum " + std::to_string((*reply)->sum);
    compage_test::record_event(file_, std::string(right ? "reply_ok " : "reply_bad ") + name() + " " + why);
    if (count_ != 0 && ++sent_ >= count_) context().request_stop();
  }

 private:
  icom::Requester<AddRequest, AddReply> service_;
  std::string file_;
  std::int64_t count_;
  std::int64_t sent_ = 0;
};

}  // namespace ports_test

namespace ports_test {
// Crashes its process after a while, for the supervision tests: abort, a segfault, an
// uncaught exception (System catches it: the process exits 1), exit(3), or a loop that
// returns (its process, with nothing else to run, exits 0).
class Crasher : public compage::Component {
 public:
  static compage::Schema parameters() {
    return {Parameter::string("how", "abort", "how to crash")
                .choices({"abort", "segv", "throw", "exit", "return"}),
            Parameter::duration("after", std::chrono::milliseconds(100), "when")};
  }
  explicit Crasher(compage::Context& ctx)
      : Component(ctx), how_(param<std::string>("how")), after_(param<compage::Duration>("after")) {}
  void run() override {
    context().sleep_for(after_);
    if (stop_requested()) return;
    if (how_ == "abort") std::abort();
    if (how_ == "segv") std::raise(SIGSEGV);
    if (how_ == "exit") std::exit(3);
    if (how_ == "return") return;
    throw std::runtime_error("crasher: an exception");
  }

 private:
  std::string how_;
  compage::Duration after_;
};
}  // namespace ports_test

COMPAGE_COMPONENT(crasher, ports_test::Crasher, "crashes its process after a while")
COMPAGE_COMPONENT(number_source, ports_test::NumberSource, "publishes numbers")
COMPAGE_COMPONENT(number_sink, ports_test::NumberSink, "subscribes to numbers, records them")
COMPAGE_COMPONENT(text_sink, ports_test::TextSink, "subscribes to text")
COMPAGE_COMPONENT(number_pusher, ports_test::NumberPusher, "pushes numbers")
COMPAGE_COMPONENT(number_puller, ports_test::NumberPuller, "pulls numbers, records them")
COMPAGE_COMPONENT(adder_server, ports_test::AdderServer, "replies a + b")
COMPAGE_COMPONENT(adder_client, ports_test::AdderClient, "asks for a + b, checks the replies")
