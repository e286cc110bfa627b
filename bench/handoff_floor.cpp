#include "handoff_floor.hpp"

#include <linux/futex.h>
#include <pthread.h>
#include <sched.h>
#include <sys/mman.h>
#include <sys/syscall.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cstring>
#include <new>
#include <stdexcept>
#include <thread>

namespace bench {
namespace {

std::int64_t now_ns() {
  return std::chrono::duration_cast<std::chrono::nanoseconds>(
             std::chrono::steady_clock::now().time_since_epoch())
      .count();
}

// Shared futexes (no FUTEX_PRIVATE_FLAG) so the same code works across processes.
void futex_wait(std::atomic<std::uint32_t>& word, std::uint32_t expected) {
  syscall(SYS_futex, reinterpret_cast<std::uint32_t*>(&word), FUTEX_WAIT, expected, nullptr, nullptr, 0);
}
void futex_wake(std::atomic<std::uint32_t>& word) {
  syscall(SYS_futex, reinterpret_cast<std::uint32_t*>(&word), FUTEX_WAKE, 1, nullptr, nullptr, 0);
}

inline void cpu_relax() {
  __builtin_ia32_pause();
}

struct Channel {
  alignas(64) std::atomic<std::uint32_t> sent{0};
  alignas(64) std::atomic<std::uint32_t> acked{0};
  alignas(64) std::atomic<std::int64_t> send_time{0};
  alignas(64) std::int64_t latencies[1];  // really `iterations` entries (process variant)
};

void wait_for(std::atomic<std::uint32_t>& word, std::uint32_t value, Wake wake) {
  while (true) {
    const std::uint32_t seen = word.load(std::memory_order_acquire);
    if (seen == value) return;
    if (wake == Wake::futex) {
      futex_wait(word, seen);
    } else {
      cpu_relax();
    }
  }
}

void publish(std::atomic<std::uint32_t>& word, std::uint32_t value, Wake wake) {
  word.store(value, std::memory_order_release);
  if (wake == Wake::futex) futex_wake(word);
}

void sender(Channel& ch, int iterations, Wake wake) {
  for (int i = 1; i <= iterations; ++i) {
    ch.send_time.store(now_ns(), std::memory_order_relaxed);
    publish(ch.sent, static_cast<std::uint32_t>(i), wake);
    wait_for(ch.acked, static_cast<std::uint32_t>(i), wake);
  }
}

void receiver(Channel& ch, int iterations, Wake wake, std::int64_t* out) {
  for (int i = 1; i <= iterations; ++i) {
    wait_for(ch.sent, static_cast<std::uint32_t>(i), wake);
    out[i - 1] = now_ns() - ch.send_time.load(std::memory_order_relaxed);
    publish(ch.acked, static_cast<std::uint32_t>(i), wake);
  }
}

struct Stream {
  alignas(64) std::atomic<std::uint32_t> sent{0};
  alignas(64) std::atomic<std::uint32_t> taken{0};
};

void stream_writer(Stream& stream, int count, std::uint32_t depth) {
  for (std::uint32_t i = 1; i <= static_cast<std::uint32_t>(count); ++i) {
    while (i - stream.taken.load(std::memory_order_acquire) > depth) cpu_relax();
    stream.sent.store(i, std::memory_order_release);
  }
}

void stream_reader(Stream& stream, int count) {
  for (std::uint32_t i = 1; i <= static_cast<std::uint32_t>(count); ++i) {
    while (stream.sent.load(std::memory_order_acquire) < i) cpu_relax();
    stream.taken.store(i, std::memory_order_release);
  }
}

int last_cpu() {
  return std::max(0, static_cast<int>(std::thread::hardware_concurrency()) - 1);
}

}  // namespace

void pin_to_cpu(int cpu) {
  cpu_set_t set;
  CPU_ZERO(&set);
  CPU_SET(static_cast<std::size_t>(cpu), &set);
  pthread_setaffinity_np(pthread_self(), sizeof set, &set);
}

Latency summarise(std::vector<std::int64_t> samples) {
  Latency out;
  if (samples.empty()) return out;
  std::sort(samples.begin(), samples.end());
  out.samples = samples.size();
  out.median_ns = static_cast<double>(samples[samples.size() / 2]);
  out.p99_ns = static_cast<double>(samples[std::min(samples.size() - 1, samples.size() * 99 / 100)]);
  return out;
}

Latency thread_handoff(Wake wake, int iterations, bool pin) {
  Channel ch;
  std::vector<std::int64_t> latencies(static_cast<std::size_t>(iterations));
  std::thread rx([&] {
    if (pin) pin_to_cpu(last_cpu());
    receiver(ch, iterations, wake, latencies.data());
  });
  if (pin) pin_to_cpu(0);
  sender(ch, iterations, wake);
  rx.join();
  pin_to_cpu(0);
  cpu_set_t all;
  CPU_ZERO(&all);
  for (int c = 0; c <= last_cpu(); ++c) CPU_SET(static_cast<std::size_t>(c), &all);
  pthread_setaffinity_np(pthread_self(), sizeof all, &all);
  return summarise(std::move(latencies));
}

Latency process_handoff(Wake wake, int iterations, bool pin) {
  const std::size_t bytes = sizeof(Channel) + sizeof(std::int64_t) * static_cast<std::size_t>(iterations);
  void* memory = mmap(nullptr, bytes, PROT_READ | PROT_WRITE, MAP_SHARED | MAP_ANONYMOUS, -1, 0);
  if (memory == MAP_FAILED) throw std::runtime_error("mmap failed");
  auto* ch = new (memory) Channel();
  const pid_t child = fork();
  if (child == 0) {
    if (pin) pin_to_cpu(last_cpu());
    receiver(*ch, iterations, wake, ch->latencies);
    _exit(0);
  }
  if (pin) pin_to_cpu(0);
  sender(*ch, iterations, wake);
  int status = 0;
  waitpid(child, &status, 0);
  std::vector<std::int64_t> latencies(ch->latencies, ch->latencies + iterations);
  munmap(memory, bytes);
  cpu_set_t all;
  CPU_ZERO(&all);
  for (int c = 0; c <= last_cpu(); ++c) CPU_SET(static_cast<std::size_t>(c), &all);
  pthread_setaffinity_np(pthread_self(), sizeof all, &all);
  return summarise(std::move(latencies));
}

double stream_rate(bool processes, int count, std::uint32_t depth, bool pin) {
  void* memory = mmap(nullptr, sizeof(Stream), PROT_READ | PROT_WRITE, MAP_SHARED | MAP_ANONYMOUS, -1, 0);
  if (memory == MAP_FAILED) throw std::runtime_error("mmap failed");
  auto* stream = new (memory) Stream();
  std::int64_t start = 0;
  pid_t child = -1;
  if (processes) {
    child = fork();
    if (child == 0) {
      if (pin) pin_to_cpu(last_cpu());
      stream_reader(*stream, count);
      _exit(0);
    }
    if (pin) pin_to_cpu(0);
    start = now_ns();
    stream_writer(*stream, count, depth);
    while (stream->taken.load(std::memory_order_acquire) < static_cast<std::uint32_t>(count)) cpu_relax();
  } else {
    std::thread rx([&] {
      if (pin) pin_to_cpu(last_cpu());
      stream_reader(*stream, count);
    });
    if (pin) pin_to_cpu(0);
    start = now_ns();
    stream_writer(*stream, count, depth);
    rx.join();
  }
  const double seconds = static_cast<double>(now_ns() - start) / 1e9;
  if (child > 0) {
    int status = 0;
    waitpid(child, &status, 0);
  }
  munmap(memory, sizeof(Stream));
  cpu_set_t all;
  CPU_ZERO(&all);
  for (int c = 0; c <= last_cpu(); ++c) CPU_SET(static_cast<std::size_t>(c), &all);
  pthread_setaffinity_np(pthread_self(), sizeof all, &all);
  return seconds > 0 ? count / seconds : 0;
}

Latency memcpy_cost(std::size_t bytes, int iterations) {
  // Rotate over buffers that together exceed the last-level cache, so every copy is cold.
  const std::size_t rotation = std::max<std::size_t>(2, (64u << 20) / std::max<std::size_t>(bytes, 1));
  const std::size_t count = std::min<std::size_t>(rotation, 64);
  std::vector<std::vector<unsigned char>> sources(count, std::vector<unsigned char>(bytes, 1));
  std::vector<unsigned char> destination(bytes);
  std::vector<std::int64_t> samples;
  for (int i = 0; i < iterations; ++i) {
    const auto& source = sources[static_cast<std::size_t>(i) % count];
    const std::int64_t start = now_ns();
    std::memcpy(destination.data(), source.data(), bytes);
    samples.push_back(now_ns() - start);
    asm volatile("" : : "r"(destination.data()) : "memory");
  }
  return summarise(std::move(samples));
}

}  // namespace bench
