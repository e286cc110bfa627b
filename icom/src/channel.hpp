#pragma once
// Channel: the slot protocol of one topic over a block of memory laid out as in layout.hpp.
// Both zero-copy transports use it: InprocTransport on the heap, ShmTransport in a POSIX
// shared-memory segment. A Channel object is one participant's process-local view.
//
// Every change of shared state happens under the segment's robust, process-shared mutex;
// the critical sections are a few loads and stores (no allocation, no syscall), and a
// participant killed inside one is repaired by the next locker (EOWNERDEAD). Waiting happens
// outside the lock, on futex words that writers bump.

#include <atomic>
#include <chrono>
#include <cstddef>
#include <cstdint>
#include <string>
#include <string_view>

#include "icom/internal/topic_transport.hpp"
#include "icom/result.hpp"
#include "layout.hpp"
#include "process_identity.hpp"

namespace icom::internal {

struct WaitContext {
  Clock::time_point deadline;
  WaitStrategy strategy = WaitStrategy::block;
  const std::atomic<bool>* stop = nullptr;
};

class Channel {
 public:
  enum class AttachOutcome {
    joined,     // `participant` is ours
    retry,      // the segment is being unlinked: open the name again
    abandoned,  // every participant was dead: we marked it closing; unlink it and retry
  };

  // The shape a topic with these options and types needs. @throws Error when out of bounds.
  static Geometry geometry_for(const TopicOptions& options, Pattern pattern, const TopicSpec& spec);
  // Lays out a fresh, zeroed block and joins the creator as participant 0. The block is not
  // ready (magic unset) until publish_ready(). @throws Error if the mutex cannot be set up.
  static std::uint32_t initialise(std::byte* base, const Geometry& geometry, const TopicSpec& spec, Role role,
                                  bool cross_process);
  static void publish_ready(std::byte* base) noexcept;
  enum class Readiness { initialising, ready, corrupt };
  static Readiness readiness(const std::byte* base) noexcept;

  // A view of an initialised block of `size` bytes. @throws Error when the header is not a
  // valid icom layout of exactly that size (naming `what`, the segment or topic).
  Channel(std::byte* base, std::size_t size, std::string_view topic, std::string_view what, bool cross_process);

  // @throws Error when the topic's type or shape differs from ours, or no place is left.
  AttachOutcome attach(const Geometry& wanted, const TopicSpec& spec, Role role, std::uint32_t& participant);
  // Leaves; true when it was the last participant (the segment is then marked closing).
  bool leave(std::uint32_t participant) noexcept;

  Result<SlotView> loan(std::uint32_t participant, Lane lane, std::size_t size, const WaitContext& wait) noexcept;
  Result<void> publish(std::uint32_t participant, SlotView& slot, const WaitContext& wait) noexcept;
  void discard(std::uint32_t participant, const SlotView& slot) noexcept;
  Result<SlotView> take(std::uint32_t participant, Lane lane, std::uint64_t correlation,
                        const WaitContext& wait) noexcept;
  void release(std::uint32_t participant, const SlotView& slot) noexcept;
  void withdraw(std::uint32_t participant, std::uint64_t correlation) noexcept;

  // Wakes every waiter of this topic (they re-check; those whose endpoint is closed stop).
  void wake_all() noexcept;
  // Reclaims what dead processes held; returns how many participants were dead.
  std::size_t reap() noexcept;

  const Geometry& geometry() const noexcept { return geometry_; }
  std::string_view topic() const noexcept { return topic_; }

 private:
  class Guard;
  Result<Guard> lock() noexcept;

  SegmentHeader& header() const noexcept { return *reinterpret_cast<SegmentHeader*>(base_); }
  ParticipantRecord& participant(std::uint32_t index) const noexcept;
  std::uint32_t& hold(std::uint32_t participant, std::uint32_t lane, std::uint32_t slot) const noexcept;
  LaneHeader& lane_header(std::uint32_t lane) const noexcept;
  SlotHeader& slot(std::uint32_t lane, std::uint32_t index) const noexcept;
  std::byte* payload(std::uint32_t lane, std::uint32_t index) const noexcept;

  bool check_lane_locked(std::uint32_t lane) const noexcept;
  bool valid_view(std::uint32_t participant, const SlotView& view) const noexcept;
  std::uint32_t queued_count_locked(std::uint32_t lane) const noexcept;
  std::uint32_t oldest_queued_locked(std::uint32_t lane, bool unheld_only) const noexcept;
  enum class Room { ready, wait, corrupt };
  Room make_room_locked(std::uint32_t lane, SlotView& view) noexcept;
  std::uint32_t find_take_locked(std::uint32_t participant, std::uint32_t lane, std::uint64_t correlation) noexcept;
  void free_slot_locked(std::uint32_t lane, std::uint32_t index) noexcept;
  void retire_locked(std::uint32_t lane, std::uint32_t index) noexcept;
  bool drop_participant_locked(std::uint32_t index) noexcept;
  std::size_t reap_locked() noexcept;
  void repair_locked() noexcept;
  std::uint32_t active_count_locked() const noexcept;
  SlotView view_of(std::uint32_t lane, std::uint32_t index) const noexcept;
  ErrorInfo error(Errc code) const noexcept { return ErrorInfo(code, topic_); }

  std::byte* base_;
  Geometry geometry_;  // copied from the header once, validated: the only shape we trust
  std::string topic_;
  bool cross_process_;
  pid_t own_pid_;
};

}  // namespace icom::internal
