// The components of docs/components.md, "Ports and endpoints": heartbeat publishes, listener
// reacts to each beat in a handler, sum_server answers requests, sum_client asks. Wired by
// configs/ports-example.ini.

#include <compage/component.hpp>

#include <atomic>
#include <cstdint>

namespace examples {

// Messages are trivially copyable structs (or icom::Frame); ICOM_MESSAGE names them for the
// topic's type check.
struct Beat {
  std::uint64_t count = 0;
};
struct AddRequest {
  std::int64_t a = 0, b = 0;
};
struct AddReply {
  std::int64_t sum = 0;
};

}  // namespace examples

ICOM_MESSAGE(examples::Beat, "examples::Beat");
ICOM_MESSAGE(examples::AddRequest, "examples::AddRequest");
ICOM_MESSAGE(examples::AddReply, "examples::AddReply");

namespace examples {

// A publisher: one beat per period, written in place in a loaned slot.
class Heartbeat : public compage::PeriodicComponent {
 public:
  static constexpr double default_rate_hz = 20;
  static compage::Ports ports() { return {compage::Port::publisher<Beat>("beats", "one beat per period")}; }
  explicit Heartbeat(compage::Context& ctx) : PeriodicComponent(ctx), out_(ctx.publisher<Beat>("beats")) {}

  void step() override {
    auto loan = out_.loan();  // a slot of the topic
    if (!loan) return log().warn("no slot: {}", loan.error().message());
    (*loan)->count = ++count_;
    if (auto sent = out_.publish(std::move(*loan)); !sent)
      log().warn("beat {} not sent: {}", count_, sent.error().message());
  }

 private:
  icom::Publisher<Beat> out_;
  std::uint64_t count_ = 0;
};

// A subscriber with a handler: icom calls it for each message (in a thread of the endpoint's
// own on inproc and shm, in Cyclone's on DDS); run() has nothing left to do but wait.
class Listener : public compage::Component {
 public:
  static compage::Schema parameters() {
    return {
        compage::Parameter::integer("expect", 20, "stop the system after this many beats; 0 = never").min(0)};
  }
  static compage::Ports ports() { return {compage::Port::subscriber<Beat>("beats", "the beats to count")}; }
  explicit Listener(compage::Context& ctx)
      : Component(ctx), in_(ctx.subscriber<Beat>("beats")), expect_(param<std::uint64_t>("expect")) {
    in_.on_message([this](const icom::Sample<Beat>& beat) {
      const auto seen = ++seen_;
      if (seen % 10 == 0) log().info("beat {} ({} seen)", beat->count, seen);
      if (seen == expect_) {
        log().info("{} beats seen: stopping the system", seen);
        context().request_system_stop();  // thread-safe: the handler runs in another thread
      }
    });
  }
  void run() override {
    while (context().sleep_for(std::chrono::seconds(1))) {  // false once a stop is requested
    }
  }

 private:
  icom::Subscriber<Beat> in_;
  std::uint64_t expect_;
  std::atomic<std::uint64_t> seen_{0};
};

// A REQ-REP service: each request reaches one replier, its reply goes back to the requester.
class SumServer : public compage::Component {
 public:
  static compage::Ports ports() { return {compage::Port::replier<AddRequest, AddReply>("sums", "a + b")}; }
  explicit SumServer(compage::Context& ctx)
      : Component(ctx), service_(ctx.replier<AddRequest, AddReply>("sums")) {}
  void run() override {
    while (!stop_requested()) {  // serve() returns on a request, a timeout or a stop
      (void)service_.serve([](const AddRequest& r) { return AddReply{r.a + r.b}; },
                           std::chrono::milliseconds(100));
    }
  }

 private:
  icom::Replier<AddRequest, AddReply> service_;
};

// Its client: one request per period, `count` of them, then this instance is done
// (request_stop()); the rest of the system carries on.
class SumClient : public compage::PeriodicComponent {
 public:
  static constexpr double default_rate_hz = 5;
  static compage::Schema parameters() {
    return {compage::Parameter::integer("count", 3, "requests to make, then this instance is done").min(1)};
  }
  static compage::Ports ports() { return {compage::Port::requester<AddRequest, AddReply>("sums", "a + b")}; }
  explicit SumClient(compage::Context& ctx)
      : PeriodicComponent(ctx),
        service_(ctx.requester<AddRequest, AddReply>("sums")),
        count_(param<std::int64_t>("count")) {}

  void step() override {
    const AddRequest question{sent_, 100};
    auto reply = service_.request(question, std::chrono::seconds(1));  // a timeout, not a hang
    if (reply)
      log().info("{} + {} = {}", question.a, question.b, (*reply)->sum);
    else
      log().warn("no answer: {}", reply.error().message());
    if (++sent_ == count_) context().request_stop();
  }

 private:
  icom::Requester<AddRequest, AddReply> service_;
  std::int64_t count_;
  std::int64_t sent_ = 0;
};

}  // namespace examples

COMPAGE_COMPONENT(heartbeat, examples::Heartbeat, "publishes a beat per period (docs/components.md)")
COMPAGE_COMPONENT(listener, examples::Listener, "counts beats in a handler (docs/components.md)")
COMPAGE_COMPONENT(sum_server, examples::SumServer, "answers a + b (docs/components.md)")
COMPAGE_COMPONENT(sum_client, examples::SumClient, "asks the sum_server (docs/components.md)")
