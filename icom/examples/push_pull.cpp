// PUSH-PULL: frames go to a pool of workers, each frame to exactly one of them; the
// sequence number lets a later stage put the results back in order.

#include <atomic>
#include <chrono>
#include <cstdio>
#include <thread>
#include <vector>

#include "icom/icom.hpp"

int main() {
  using namespace std::chrono_literals;
  icom::Domain domain("example-push-pull");
  icom::TopicOptions topic{.name = "camera/frames", .transport = icom::Transport::inproc};
  topic.policy = icom::Policy::block;  // a work queue: wait for a worker rather than drop
  topic.max_payload = 640 * 480;
  auto pusher = domain.pusher<icom::Frame>(topic);

  std::atomic<int> done{0};
  std::vector<std::thread> workers;
  for (int w = 0; w < 2; ++w) {
    workers.emplace_back([&, w, puller = domain.puller<icom::Frame>(topic)]() mutable {
      while (done.load() < 6) {
        auto frame = puller.receive(100ms);
        if (!frame) continue;
        std::printf("worker %d: frame #%llu, %ux%u, %zu bytes\n", w,
                    static_cast<unsigned long long>(frame->sequence()), frame->header().width,
                    frame->header().height, frame->payload().size());
        ++done;
      }
    });
  }
  for (std::uint32_t i = 0; i < 6; ++i) {
    auto loan = pusher.loan(640 * 480);
    if (!loan) return 1;
    loan->header().width = 640;
    loan->header().height = 480;
    loan->header().stride = 640;
    loan->header().pixel_format = icom::PixelFormat::gray8;
    for (auto& pixel : loan->payload()) pixel = std::byte{static_cast<unsigned char>(i)};
    (void)pusher.publish(std::move(*loan));
  }
  for (auto& worker : workers) worker.join();
}
