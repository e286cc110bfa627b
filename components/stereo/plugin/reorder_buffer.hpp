#pragma once
/// @file reorder_buffer.hpp
/// @brief Restores the order of items that arrive out of order (stereo replicas finishing
/// frames at different times), bounded, with a timeout for gaps (a frame that never comes).

#include <chrono>
#include <cstddef>
#include <cstdint>
#include <map>
#include <optional>
#include <utility>

namespace stereo::pipeline {

/// @brief Items keyed by sequence number, released strictly in increasing order.
///
/// pop() releases the lowest held item when it is the next expected one, or, giving up on the
/// missing ones (a gap: counted, never released later), when the buffer is full or the
/// lowest item has waited `timeout`. An item older than what was already released is late:
/// push() refuses it (counted), so the output never goes backwards.
/// Thread-safety: not thread-safe; one thread owns it.
template <class T>
class ReorderBuffer {
 public:
  using Clock = std::chrono::steady_clock;

  /// @param capacity items held at most (>= 1); @param first the first sequence expected.
  ReorderBuffer(std::size_t capacity, Clock::duration timeout, std::uint64_t first = 1)
      : capacity_(capacity < 1 ? 1 : capacity), timeout_(timeout), next_(first) {}

  /// @return false if `sequence` is late (below the next expected) or a duplicate; the
  /// item is then not taken.
  bool push(std::uint64_t sequence, T item, Clock::time_point now = Clock::now()) {
    if (sequence < next_ || items_.count(sequence) != 0) {
      ++late_;
      return false;
    }
    if (sequence < highest_) ++reordered_;  // a later item came first
    highest_ = sequence > highest_ ? sequence : highest_;
    items_.emplace(sequence, Entry{std::move(item), now});
    return true;
  }

  /// @brief The next item in order, if one may be released now.
  std::optional<std::pair<std::uint64_t, T>> pop(Clock::time_point now = Clock::now()) {
    if (items_.empty()) return std::nullopt;
    auto lowest = items_.begin();
    if (lowest->first != next_) {
      const bool full = items_.size() >= capacity_;
      const bool waited = now - lowest->second.arrived >= timeout_;
      if (!full && !waited) return std::nullopt;
      gaps_ += lowest->first - next_;
    }
    return release(lowest);
  }

  /// @brief The lowest item whatever the gap (to drain at shutdown).
  std::optional<std::pair<std::uint64_t, T>> pop_any() {
    if (items_.empty()) return std::nullopt;
    auto lowest = items_.begin();
    gaps_ += lowest->first - next_;
    return release(lowest);
  }

  /// @brief When pop() may release something because of the timeout (nullopt if empty).
  std::optional<Clock::time_point> deadline() const {
    if (items_.empty()) return std::nullopt;
    return items_.begin()->second.arrived + timeout_;
  }

  std::size_t size() const { return items_.size(); }
  bool empty() const { return items_.empty(); }
  std::uint64_t next_expected() const { return next_; }
  std::uint64_t gaps() const { return gaps_; }     ///< sequence numbers given up on
  std::uint64_t late() const { return late_; }     ///< items refused by push()
  std::uint64_t reordered() const { return reordered_; }  ///< items that arrived before an earlier one

 private:
  struct Entry {
    T item;
    Clock::time_point arrived;
  };
  std::optional<std::pair<std::uint64_t, T>> release(typename std::map<std::uint64_t, Entry>::iterator it) {
    std::pair<std::uint64_t, T> out{it->first, std::move(it->second.item)};
    next_ = it->first + 1;
    items_.erase(it);
    return out;
  }

  std::size_t capacity_;
  Clock::duration timeout_;
  std::uint64_t next_;
  std::map<std::uint64_t, Entry> items_;
  std::uint64_t gaps_ = 0;
  std::uint64_t late_ = 0;
  std::uint64_t reordered_ = 0;
  std::uint64_t highest_ = 0;
};

}  // namespace stereo::pipeline
