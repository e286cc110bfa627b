#pragma once
// Channel: the slot protocol of one topic over a block of memory laid out as in layout.hpp.
// Both zero-copy transports use it: InprocTransport on the heap, ShmTransport in a POSIX
// shared-memory segment. A Channel object is one participant's process-local view.
//
// Writers (loan, publish, discard) and every reclamation (freeing slots, reaping the dead,
// REQ-REP) work under the segment's lock, a futex word holding the holder's thread id (no
// pthread mutex: its state in memory others can write could abort us, glibc asserts on it);
// the critical sections are a few loads and stores (no allocation, no syscall), and a lock
// whose holder is not a live thread (killed inside one, or a scribbled word) is taken over
// and what it protects repaired by the next locker. Waiting happens outside the lock, on
// futex words that writers bump.
//
// Readers of PUB-SUB and PUSH-PULL take and release without the lock (the latency-critical
// path: no lock line bouncing between writer and reader, no lock-holder preemption):
//  - take: find a queued slot, announce the hold in our own hold cell (seq_cst RMW), then
//    re-check that the slot is still queued with the sequence we chose; else undo. A PULL
//    then claims it exactly once with a CAS queued -> retired.
//  - a slot leaves `queued` only by a store of `retired` (or that CAS), and is freed only
//    by whoever, after that, sums its hold column and finds 0 (always under the lock).
//  Both sides being seq_cst (Dekker), either the reader's re-check sees the slot retired
//  (and undoes), or the freer's sum sees the reader's hold (and leaves the slot retired for
//  the last holder to free). A hold cell is one word owned by one participant, so whatever
//  instant a process dies at, the hold matrix still says exactly what it held.
// The shared words involved (slot state and sequence, hold cells, cursors) are accessed only
// through std::atomic_ref.
//
// keep_latest writers of PUB-SUB and PUSH-PULL publish without the lock too: the slot is
// theirs (loaned, owner recorded under the lock at loan), the sequence comes from a
// fetch_add, and the slot goes loaned -> queued by one release store, so whatever instant
// the writer dies at, the slot is either its loan (reclaimed by whoever reaps it) or an
// ordinary queued message. The push-out of the oldest message (and every reclamation) still
// happens under the lock: PUSH-PULL right after the publish, readers already woken; PUB-SUB
// in the next loan's critical section (a keep_latest subscriber only takes the newest, so the
// older ones are only slots to reuse). Policy::block and REQ-REP publish under the lock
// (room and order must be decided atomically there).
//
// The lane's head (the slot of the newest publish and the sequence counter, on the cache line
// readers poll) lets a subscriber go straight to the newest message: it announces its hold
// on that slot and checks it is queued with the last sequence drawn; anything else (a race,
// a publish in progress, a torn or scribbled hint) falls back to the scan of the slot table.
// A last sequence below the subscriber's cursor means nothing new: no scan.

#include <atomic>
#include <chrono>
#include <cstddef>
#include <cstdint>
#include <string>
#include <string_view>

#include "channel/layout.hpp"
#include "channel/wait.hpp"
#include "icom/internal/topic_transport.hpp"
#include "icom/result.hpp"
#include "process_identity.hpp"
#include "publish_clock.hpp"

namespace icom::internal {

struct WaitContext {
  Clock::time_point deadline;
  WaitStrategy strategy = WaitStrategy::block;
  const std::atomic<bool>* stop = nullptr;
  // When >= 0, `deadline` is unset and is `timeout` after the first wait begins: a writer
  // that never waits never reads the clock (~80 ns per read on this VM).
  std::chrono::nanoseconds timeout{-1};
  // TopicOptions::timestamps: publish stamps publish_time_ns, take reads receive_time_ns.
  bool timestamps = true;
  Clock::time_point deadline_now() const noexcept {
    return timeout.count() >= 0 ? deadline_after(timeout) : deadline;
  }
};

// Hidden: internal to the library, so its calls are direct and may be inlined (with -fPIC,
// a default-visibility member is interposable: every call goes through the PLT, none inlines).
class __attribute__((visibility("hidden"))) Channel {
 public:
  enum class AttachOutcome {
    joined,      // `participant` is ours
    retry,       // the segment is being unlinked: open the name again
    abandoned,   // every participant was dead: we marked it closing; unlink it and retry
    unlockable,  // its lock stayed held by a live thread (a stopped process, or a scribble)
  };

  // The shape a topic with these options and types needs. @throws Error when out of bounds.
  static Geometry geometry_for(const TopicOptions& options, Pattern pattern, const TopicSpec& spec);
  // Lays out a fresh, zeroed block and joins the creator as participant 0. The block is not
  // ready (magic unset) until publish_ready().
  static std::uint32_t initialise(std::byte* base, const Geometry& geometry, const TopicSpec& spec,
                                  Role role);
  static void publish_ready(std::byte* base) noexcept;
  enum class Readiness { initialising, ready, corrupt };
  static Readiness readiness(const std::byte* base) noexcept;

  // A view of an initialised block of `size` bytes. @throws Error when the header is not a
  // valid icom layout of exactly that size (naming `what`, the segment or topic).
  Channel(std::byte* base, std::size_t size, std::string_view topic, std::string_view what,
          bool cross_process);

  // @throws Error when the topic's type or shape differs from ours, or no place is left.
  AttachOutcome attach(const Geometry& wanted, const TopicSpec& spec, Role role, std::uint32_t& participant);
  // Leaves; true when it was the last participant (the segment is then marked closing).
  bool leave(std::uint32_t participant) noexcept;
  // The active participants of that role (a writer's readers: Pusher::wait_for_readers); 0
  // when the lock cannot be taken.
  std::uint32_t count_role(Role role) noexcept;

  Result<SlotView> loan(std::uint32_t participant, Lane lane, std::size_t size,
                        const WaitContext& wait) noexcept;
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

  // Addressing, from the process-local geometry only. Defined here so they inline: out of
  // line, every one is a call through the PLT (this is a shared library), on every slot
  // scanned.
  SegmentHeader& header() const noexcept { return *reinterpret_cast<SegmentHeader*>(base_); }
  ParticipantRecord& participant(std::uint32_t index) const noexcept {
    return *reinterpret_cast<ParticipantRecord*>(base_ + geometry_.participants_offset +
                                                 index * sizeof(ParticipantRecord));
  }
  std::uint32_t* hold_cell(std::uint32_t p, std::uint32_t lane, std::uint32_t s) const noexcept {
    const std::size_t column = static_cast<std::size_t>(lane) * geometry_.slot_count + s;
    return reinterpret_cast<std::uint32_t*>(base_ + geometry_.holds_offset + column * geometry_.hold_stride +
                                            p * sizeof(std::uint32_t));
  }
  std::atomic_ref<std::uint32_t> hold(std::uint32_t p, std::uint32_t lane, std::uint32_t s) const noexcept {
    return std::atomic_ref<std::uint32_t>(*hold_cell(p, lane, s));
  }
  LaneHeader& lane_header(std::uint32_t lane) const noexcept {
    return *reinterpret_cast<LaneHeader*>(base_ + geometry_.lane_offset[lane]);
  }
  SlotHeader& slot(std::uint32_t lane, std::uint32_t index) const noexcept {
    return *reinterpret_cast<SlotHeader*>(base_ + geometry_.lane_offset[lane] + sizeof(LaneHeader) +
                                          index * geometry_.slot_stride[lane]);
  }
  std::byte* payload(std::uint32_t lane, std::uint32_t index) const noexcept {
    return reinterpret_cast<std::byte*>(&slot(lane, index)) + sizeof(SlotHeader);
  }
  std::atomic_ref<std::uint32_t> state_of(std::uint32_t lane, std::uint32_t s) const noexcept {
    return std::atomic_ref<std::uint32_t>(slot(lane, s).state);
  }
  std::atomic_ref<std::uint64_t> sequence_of(std::uint32_t lane, std::uint32_t s) const noexcept {
    return std::atomic_ref<std::uint64_t>(slot(lane, s).sequence);
  }
  std::atomic_ref<std::uint64_t> size_of(std::uint32_t lane, std::uint32_t s) const noexcept {
    return std::atomic_ref<std::uint64_t>(slot(lane, s).size);
  }
  std::atomic_ref<std::uint64_t> cursor_of(std::uint32_t p) const noexcept {
    return std::atomic_ref<std::uint64_t>(participant(p).cursor);
  }
  std::uint64_t holders(std::uint32_t lane, std::uint32_t slot) const noexcept;

  bool check_lane_locked(std::uint32_t lane) const noexcept;
  bool valid_view(std::uint32_t participant, const SlotView& view) const noexcept;
  std::uint32_t queued_count_locked(std::uint32_t lane) const noexcept;
  std::uint32_t oldest_queued_locked(std::uint32_t lane, bool unheld_only) const noexcept;
  enum class Room { ready, wait };
  Room make_room_locked(std::uint32_t lane, SlotView& view, std::uint32_t limit) noexcept;
  std::uint32_t find_take_locked(std::uint32_t participant, std::uint32_t lane,
                                 std::uint64_t correlation) noexcept;
  enum class Take { took, empty, contended, corrupt };
  Take take_lock_free(std::uint32_t participant, std::uint32_t lane, SlotView& view, bool& freed, bool locked,
                      bool timed) noexcept;
  bool unhold(std::uint32_t participant, std::uint32_t lane, std::uint32_t slot) noexcept;
  Result<void> publish_lock_free(std::uint32_t participant, SlotView& view, bool stamp) noexcept;
  std::uint64_t advance_head(LaneHeader& lane, std::uint32_t index) noexcept;
  bool free_if_unheld_locked(std::uint32_t lane, std::uint32_t index) noexcept;
  void free_slot_locked(std::uint32_t lane, std::uint32_t index) noexcept;
  bool retire_locked(std::uint32_t lane, std::uint32_t index) noexcept;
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
  // The futexes of the block's words: shared in a segment other processes map, private on
  // the heap (inproc: no page lookup per wait and wake, as for DDS's arrivals word).
  FutexScope futex_scope_;
  pid_t own_pid_;
  // publish_time_ns and receive_time_ns (WaitContext::timestamps); publish and take run on the
  // endpoint's thread only.
  PublishClock clock_;
  // busy_poll readers time one take in 8 (receive_time_ns 0 otherwise): the clock read costs
  // as much as the rest of a busy-poll take on this VM; the latency histogram stays a fair
  // sample. Every other reader times every take.
  std::uint32_t busy_poll_takes_ = 0;
};

}  // namespace icom::internal
