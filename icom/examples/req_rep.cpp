// REQ-REP: a requester sends a request and waits for the reply with the same correlation id;
// a timeout returns an error instead of hanging.

#include <chrono>
#include <cstdio>
#include <thread>

#include "icom/icom.hpp"

struct Query {
  int a, b;
};
struct Sum {
  int value;
};
ICOM_MESSAGE(Query, "example::Query");
ICOM_MESSAGE(Sum, "example::Sum");

int main() {
  using namespace std::chrono_literals;
  icom::Domain domain("example-req-rep");
  const icom::TopicOptions topic{.name = "calculator/add", .transport = icom::Transport::inproc};
  auto replier = domain.replier<Query, Sum>(topic);
  auto requester = domain.requester<Query, Sum>(topic);

  std::thread server([&] {
    for (int i = 0; i < 3; ++i) (void)replier.serve([](const Query& q) { return Sum{q.a + q.b}; }, 1s);
  });
  for (int i = 0; i < 3; ++i) {
    auto reply = requester.request(Query{i, 10}, 1s);
    if (!reply) return std::fprintf(stderr, "%s\n", reply.error().message().c_str()), 1;
    std::printf("%d + 10 = %d\n", i, (*reply)->value);
  }
  server.join();
  domain.shutdown();  // wakes anything still waiting
}
