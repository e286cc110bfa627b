// icom_test_peer: the other process of the multi-process tests.
//
//   icom_test_peer ROLE key=value...
//   keys: system, topic, count (default 1), interval_us (0), policy (keep_latest|block),
//         depth (2), delay_ms (0), idle_ms (1000), loans (1)
//   roles: publish, subscribe, hold, loan_hold, push, pull, reply, request, request_hang,
//          typed_publish, typed_reply (the generated t::Sample of typed_values.hpp)
//
// It prints one line per event ("ready", "got 7", "reply 14", "done") and flushes, so the
// test can follow it through a pipe. Exit status: 0 done, 2 bad usage, 3 an operation failed.

#include <unistd.h>

#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <map>
#include <string>
#include <thread>
#include <vector>

#include "icom/icom.hpp"
#include "test_support.hpp"
#include "typed_values.hpp"

namespace {

using namespace std::chrono_literals;
using icom_test::Answer;
using icom_test::Pose;
using icom_test::Query;

void say(const std::string& line) {
  std::printf("%s\n", line.c_str());
  std::fflush(stdout);
}

[[noreturn]] void fail(const std::string& why) {
  say("error " + why);
  std::exit(3);
}

[[noreturn]] void sleep_forever() {
  for (;;) std::this_thread::sleep_for(1h);
}

}  // namespace

int main(int argc, char** argv) {
  if (argc < 2) return 2;
  const std::string role = argv[1];
  std::map<std::string, std::string> args{{"count", "1"},   {"interval_us", "0"}, {"policy", "keep_latest"},
                                          {"depth", "2"},   {"delay_ms", "0"},    {"idle_ms", "1000"},
                                          {"loans", "1"},   {"system", "peer"},   {"topic", "topic"},
                                          {"announce", "0"}};
  for (int i = 2; i < argc; ++i) {
    const std::string arg = argv[i];
    const auto equals = arg.find('=');
    if (equals == std::string::npos) return 2;
    args[arg.substr(0, equals)] = arg.substr(equals + 1);
  }
  const auto number = [&](const char* key) { return std::stoull(args[key]); };
  const std::uint64_t count = number("count");
  const auto interval = std::chrono::microseconds(number("interval_us"));

  try {
    icom::Domain domain(args["system"]);
    icom::TopicOptions options{.name = args["topic"], .transport = icom::Transport::shm};
    options.policy = icom::parse_policy(args["policy"]);
    options.depth = static_cast<std::uint32_t>(number("depth"));
    options.block_timeout = 5s;

    if (role == "publish" || role == "push") {
      auto publish = [&](auto& writer) {
        say("ready");
        for (std::uint64_t i = 1; i <= count; ++i) {
          if (auto result = writer.publish(Pose{0, 0, 0, i}); !result) fail(result.error().message());
          if (i == number("announce")) say("published " + std::to_string(i));
          if (interval.count() != 0) std::this_thread::sleep_for(interval);
        }
        say("done");
        std::this_thread::sleep_for(std::chrono::milliseconds(number("delay_ms")));  // still attached
      };
      if (role == "publish") {
        auto writer = domain.publisher<Pose>(options);
        publish(writer);
      } else {
        auto writer = domain.pusher<Pose>(options);
        publish(writer);
      }
      return 0;
    }
    if (role == "typed_publish") {
      options.max_payload = 1u << 20;
      auto writer = domain.publisher<t::Sample>(options);
      say("ready");
      for (std::uint64_t i = 1; i <= count; ++i) {
        if (auto result = writer.publish(icom_test::typed_value(i)); !result) fail(result.error().message());
      }
      say("done");
      std::this_thread::sleep_for(std::chrono::milliseconds(number("delay_ms")));  // still attached
      return 0;
    }
    if (role == "typed_reply") {
      options.max_payload = 1u << 20;
      auto replier = domain.replier<t::Sample, t::Sample>(options);
      say("ready");
      for (std::uint64_t served = 0; served < count; ++served) {
        auto served_one =
            replier.serve([](const t::Sample& request) { return icom_test::typed_reply(request); }, 10s);
        if (!served_one) fail(served_one.error().message());
      }
      say("done");
      return 0;
    }
    if (role == "subscribe" || role == "hold") {
      auto reader = domain.subscriber<Pose>(options);
      say("ready");
      for (std::uint64_t i = 0; i < count; ++i) {
        auto sample = reader.receive(10s);
        if (!sample) fail(sample.error().message());
        if (role == "hold") {
          say("holding " + std::to_string(sample.value()->id));
          sleep_forever();  // killed by the test, sample in hand
        }
        say("got " + std::to_string(sample.value()->id));
      }
      say("done");
      return 0;
    }
    if (role == "loan_hold") {
      auto writer = domain.publisher<Pose>(options);
      std::vector<icom::Loan<Pose>> loans;
      for (std::uint64_t i = 0; i < number("loans"); ++i) {
        auto loan = writer.loan();
        if (!loan) fail(loan.error().message());
        loans.push_back(std::move(*loan));
      }
      say("loaned");
      sleep_forever();
    }
    if (role == "pull") {
      auto reader = domain.puller<Pose>(options);
      say("ready");
      const auto idle = std::chrono::milliseconds(number("idle_ms"));
      for (;;) {
        auto sample = reader.receive(idle);
        if (!sample) break;  // idle: the pusher is done
        say("got " + std::to_string(sample.value()->id));
        std::this_thread::sleep_for(interval);
      }
      say("done");
      return 0;
    }
    if (role == "reply") {
      auto replier = domain.replier<Query, Answer>(options);
      say("ready");
      const auto delay = std::chrono::milliseconds(number("delay_ms"));
      for (std::uint64_t served = 0; served < count;) {
        auto request = replier.receive(10s);
        if (!request) fail(request.error().message());
        std::this_thread::sleep_for(delay);
        if (auto sent = replier.reply(*request, Answer{request.value()->value * 2, request.value()->client}); !sent) {
          fail(sent.error().message());
        }
        ++served;
      }
      say("done");
      return 0;
    }
    if (role == "request" || role == "request_hang") {
      auto requester = domain.requester<Query, Answer>(options);
      say("ready");
      for (std::uint64_t i = 1; i <= count; ++i) {
        if (role == "request_hang") say("sent " + std::to_string(i));
        auto reply = requester.request(Query{i, static_cast<std::uint64_t>(::getpid())}, 10s);
        if (!reply) fail(reply.error().message());
        if (reply.value()->client != static_cast<std::uint64_t>(::getpid())) fail("someone else's reply");
        say("reply " + std::to_string(reply.value()->value));
      }
      say("done");
      return 0;
    }
  } catch (const std::exception& error) {
    fail(error.what());
  }
  return 2;
}
