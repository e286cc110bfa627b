// PUB-SUB: a publisher loans a slot, fills it in place and publishes it; every subscriber
// reads it where it lies. Swap Transport::inproc for Transport::shm and run the two halves
// in different processes: nothing else changes.

#include <chrono>
#include <cstdio>
#include <thread>

#include "icom/icom.hpp"

struct Pose {
  double x, y, theta;
};
ICOM_MESSAGE(Pose, "example::Pose");

int main() {
  using namespace std::chrono_literals;
  icom::Domain domain("example-pub-sub");
  const icom::TopicOptions topic{.name = "robot/pose", .transport = icom::Transport::inproc};
  auto publisher = domain.publisher<Pose>(topic);
  auto subscriber = domain.subscriber<Pose>(topic);

  std::thread reader([&] {
    for (int i = 0; i < 3; ++i) {
      auto sample = subscriber.receive(1s);
      if (!sample) return std::fprintf(stderr, "%s\n", sample.error().message().c_str()), void();
      std::printf("pose #%llu: x=%.1f\n", static_cast<unsigned long long>(sample->sequence()), (*sample)->x);
    }
  });
  for (int i = 0; i < 3; ++i) {
    auto loan = publisher.loan();  // zero copy: write straight into the slot
    if (!loan) return 1;
    **loan = Pose{1.0 * i, 0.0, 0.0};
    (void)publisher.publish(std::move(*loan));
    std::this_thread::sleep_for(10ms);  // keep_latest: a slow reader would skip to the newest
  }
  reader.join();
}
