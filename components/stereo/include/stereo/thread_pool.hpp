#pragma once
/// @file
/// @brief A small fixed-size thread pool that runs row bands in parallel.

#include <condition_variable>
#include <cstddef>
#include <exception>
#include <utility>
#include <functional>
#include <mutex>
#include <thread>
#include <vector>

namespace stereo {

/// @brief Runs `count` tasks on `threads` threads (the caller is one of them) and waits.
/// Workers are started once and sleep between calls, so a frame pays no thread start-up.
/// @note parallel_for() may be called from one thread at a time (calls are serialised by a
/// mutex); the pool itself may be shared.
class ThreadPool {
 public:
  /// @param threads total threads including the caller; 0 = std::thread::hardware_concurrency().
  explicit ThreadPool(int threads = 0);
  ~ThreadPool();
  ThreadPool(const ThreadPool&) = delete;
  ThreadPool& operator=(const ThreadPool&) = delete;

  int threads() const { return static_cast<int>(workers_.size()) + 1; }
  /// @brief Calls task(i) for i in [0, count), spread over the threads; returns when all are
  /// done. The first exception thrown by a task is rethrown here.
  void parallel_for(int count, const std::function<void(int)>& task);

 private:
  void work();
  void run_tasks(std::unique_lock<std::mutex>& lock);

  std::vector<std::thread> workers_;
  std::mutex call_mutex_;  // serialises parallel_for callers
  std::mutex mutex_;
  std::condition_variable wake_;
  std::condition_variable done_;
  const std::function<void(int)>* task_ = nullptr;
  int count_ = 0;
  int next_ = 0;
  int active_ = 0;
  std::size_t generation_ = 0;
  bool stop_ = false;
  std::exception_ptr error_;
};

/// @brief Splits [0, rows) into `bands` nearly equal row ranges; band i is [begin, end).
inline std::pair<int, int> band_range(int rows, int bands, int i) {
  const long long b = static_cast<long long>(rows) * i / bands;
  const long long e = static_cast<long long>(rows) * (i + 1) / bands;
  return {static_cast<int>(b), static_cast<int>(e)};
}

}  // namespace stereo
