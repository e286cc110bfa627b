#include "channel/channel.hpp"

#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <cstring>
#include <ctime>
#include <limits>
#include <new>

#include "channel/wait.hpp"
#include "icom/error.hpp"
#include "icom/frame.hpp"

namespace icom::internal {
namespace {

constexpr std::uint32_t none = std::numeric_limits<std::uint32_t>::max();
// A writer waiting for room re-checks for dead participants this often.
constexpr auto reap_interval = std::chrono::milliseconds(20);
// Nobody holds the lock longer than a few hundred nanoseconds; a lock that stays taken this
// long belongs to a stopped process or a scribbled-over segment.
constexpr auto lock_timeout = std::chrono::seconds(2);

constexpr std::uint32_t state(SlotState value) noexcept {
  return static_cast<std::uint32_t>(value);
}
// A lock-free take that keeps losing races to writers recycling slots under it goes through
// the lock instead (where writers cannot interfere) after this many tries.
constexpr int lock_free_attempts = 8;

Clock::time_point slice_end() noexcept {
  return Clock::now() + reap_interval;
}

}  // namespace

class Channel::Guard {
 public:
  Guard(std::atomic<std::uint32_t>* word, FutexScope scope) noexcept : word_(word), scope_(scope) {}
  Guard(Guard&& other) noexcept : word_(std::exchange(other.word_, nullptr)), scope_(other.scope_) {}
  Guard& operator=(Guard&&) = delete;
  ~Guard() {
    if (word_) unlock_word(*word_, scope_);
  }

 private:
  std::atomic<std::uint32_t>* word_;
  FutexScope scope_;
};

// ---- geometry -------------------------------------------------------------------------------

bool Geometry::derive() noexcept {
  if (depth == 0 || depth > max_depth) return false;
  if (slot_count <= depth || slot_count > max_slot_count) return false;
  if (participant_capacity == 0 || participant_capacity > max_participant_count) return false;
  if (lane_count == 0 || lane_count > max_lanes) return false;
  if (pattern > 2 || policy > 1) return false;
  std::size_t offset = round_up(sizeof(SegmentHeader), cache_line);
  participants_offset = offset;
  offset += sizeof(ParticipantRecord) * participant_capacity;
  holds_offset = offset;
  // Stored by slot: one column (a word per participant) per lane and slot, on its own cache
  // line(s). A reader's take writes the column of the newest slot while the writer sums the
  // column of the oldest (to free it): different lines, and a sum is one or two lines.
  hold_stride = round_up(sizeof(std::uint32_t) * participant_capacity, cache_line);
  offset += hold_stride * lane_count * slot_count;
  for (std::uint32_t lane = 0; lane < max_lanes; ++lane) {
    if (lane >= lane_count) {
      if (message_size[lane] != 0) return false;
      lane_offset[lane] = slot_stride[lane] = 0;
      continue;
    }
    if (message_size[lane] == 0 || message_size[lane] > max_message_bytes) return false;
    lane_offset[lane] = offset;
    slot_stride[lane] =
        sizeof(SlotHeader) + round_up(static_cast<std::size_t>(message_size[lane]), cache_line);
    const std::size_t lane_bytes = sizeof(LaneHeader) + slot_stride[lane] * slot_count;
    if (lane_bytes / slot_count < slot_stride[lane]) return false;
    offset += lane_bytes;
  }
  total_size = offset;
  return true;
}

std::string Geometry::mismatch(const Geometry& other) const {
  std::string out;
  auto differ = [&](const char* what, std::uint64_t mine, std::uint64_t theirs) {
    if (mine == theirs) return;
    if (!out.empty()) out += ", ";
    out +=
        std::string(what) + " " + std::to_string(theirs) + " (this endpoint: " + std::to_string(mine) + ")";
  };
  differ("pattern", pattern, other.pattern);
  differ("policy", policy, other.policy);
  differ("depth", depth, other.depth);
  differ("slots", slot_count, other.slot_count);
  differ("max_endpoints", participant_capacity, other.participant_capacity);
  differ("message bytes", message_size[0], other.message_size[0]);
  differ("reply bytes", message_size[1], other.message_size[1]);
  return out;
}

Geometry Channel::geometry_for(const TopicOptions& options, Pattern pattern, const TopicSpec& spec) {
  Geometry geometry;
  geometry.pattern = static_cast<std::uint32_t>(pattern);
  geometry.policy = static_cast<std::uint32_t>(options.policy);
  geometry.depth = options.depth;
  geometry.slot_count = options.depth + options.max_held;
  geometry.participant_capacity = options.max_endpoints;
  geometry.lane_count = pattern == Pattern::req_rep ? 2 : 1;
  geometry.frame = spec.frame;
  geometry.message_size[0] = spec.message_size[0];
  geometry.message_size[1] = pattern == Pattern::req_rep ? spec.message_size[1] : 0;
  if (!geometry.derive()) {
    throw Error("topic '" + options.name + "': depth, max_held, max_endpoints or message size out of range");
  }
  return geometry;
}

// ---- creation and attachment ----------------------------------------------------------------

std::uint32_t Channel::initialise(std::byte* base, const Geometry& geometry, const TopicSpec& spec,
                                  Role role) {
  auto* header = ::new (static_cast<void*>(base)) SegmentHeader{};
  header->version = layout_version;
  header->layout_hash = layout_hash;
  header->total_size = geometry.total_size;
  header->pattern = geometry.pattern;
  header->policy = geometry.policy;
  header->depth = geometry.depth;
  header->slot_count = geometry.slot_count;
  header->participant_capacity = geometry.participant_capacity;
  header->lane_count = geometry.lane_count;
  header->frame = geometry.frame ? 1 : 0;
  header->message_size[0] = geometry.message_size[0];
  header->message_size[1] = geometry.message_size[1];
  header->identity_hash = fnv1a(spec.identity.data(), spec.identity.size());
  std::memcpy(header->identity, spec.identity.data(), std::min(spec.identity.size(), identity_capacity - 1));

  for (std::uint32_t p = 0; p < geometry.participant_capacity; ++p) {
    ::new (static_cast<void*>(base + geometry.participants_offset + p * sizeof(ParticipantRecord)))
        ParticipantRecord{};
  }
  for (std::uint32_t lane = 0; lane < geometry.lane_count; ++lane) {
    std::byte* lane_base = base + geometry.lane_offset[lane];
    ::new (static_cast<void*>(lane_base)) LaneHeader{};
    for (std::uint32_t s = 0; s < geometry.slot_count; ++s) {
      ::new (static_cast<void*>(lane_base + sizeof(LaneHeader) + s * geometry.slot_stride[lane]))
          SlotHeader{};
    }
  }
  const ProcessIdentity self = ProcessIdentity::self();
  auto& creator = *reinterpret_cast<ParticipantRecord*>(base + geometry.participants_offset);
  creator.state = static_cast<std::uint32_t>(ParticipantState::active);
  creator.role = static_cast<std::uint32_t>(role);
  creator.pid = self.pid;
  creator.start_time = self.start_time;
  creator.incarnation = header->incarnations = 1;
  header->participants_used = 1;
  return 0;
}

void Channel::publish_ready(std::byte* base) noexcept {
  reinterpret_cast<SegmentHeader*>(base)->magic.store(segment_magic, std::memory_order_release);
}

Channel::Readiness Channel::readiness(const std::byte* base) noexcept {
  const std::uint64_t magic =
      reinterpret_cast<const SegmentHeader*>(base)->magic.load(std::memory_order_acquire);
  if (magic == segment_magic) return Readiness::ready;
  return magic == 0 ? Readiness::initialising : Readiness::corrupt;
}

Channel::Channel(std::byte* base, std::size_t size, std::string_view topic, std::string_view what,
                 bool cross_process)
    : base_(base),
      topic_(topic),
      cross_process_(cross_process),
      futex_scope_(cross_process ? FutexScope::shared : FutexScope::process),
      own_pid_(::getpid()) {
  auto fail = [&](const std::string& why) {
    throw Error(std::string(what) + " of topic '" + topic_ + "' is corrupt or incompatible: " + why);
  };
  if (size < sizeof(SegmentHeader)) fail("shorter than its header");
  const SegmentHeader& h = header();
  if (h.magic.load(std::memory_order_acquire) != segment_magic) fail("bad magic");
  if (h.version != layout_version)
    fail("layout version " + std::to_string(h.version) + ", expected " + std::to_string(layout_version));
  if (h.layout_hash != layout_hash) fail("layout hash differs (built with another icom?)");
  geometry_.pattern = h.pattern;
  geometry_.policy = h.policy;
  geometry_.depth = h.depth;
  geometry_.slot_count = h.slot_count;
  geometry_.participant_capacity = h.participant_capacity;
  geometry_.lane_count = h.lane_count;
  geometry_.frame = h.frame != 0;
  geometry_.message_size[0] = h.message_size[0];
  geometry_.message_size[1] = h.message_size[1];
  if (!geometry_.derive()) fail("counts or sizes out of range");
  if (geometry_.total_size != h.total_size || geometry_.total_size != size) {
    fail("size " + std::to_string(size) + " does not match its layout (" +
         std::to_string(geometry_.total_size) + ")");
  }
}

Channel::AttachOutcome Channel::attach(const Geometry& wanted, const TopicSpec& spec, Role role,
                                       std::uint32_t& participant_index) {
  auto guard = lock();
  if (!guard) return AttachOutcome::unlockable;
  SegmentHeader& h = header();
  if (h.closing.load(std::memory_order_acquire) != 0) return AttachOutcome::retry;
  reap_locked();
  if (cross_process_ && active_count_locked() == 0) {
    // Left behind by a run whose processes all died: start afresh.
    h.closing.store(1, std::memory_order_release);
    return AttachOutcome::abandoned;
  }
  const std::uint64_t identity_hash = fnv1a(spec.identity.data(), spec.identity.size());
  if (h.identity_hash != identity_hash) {
    std::string existing(h.identity, strnlen(h.identity, identity_capacity));
    throw Error("topic '" + topic_ + "' carries '" + existing + "', not '" + spec.identity +
                "' (type mismatch)");
  }
  if (const std::string diff = geometry_.mismatch(wanted); !diff.empty()) {
    throw Error("topic '" + topic_ + "' exists with different options: " + diff);
  }
  for (std::uint32_t p = 0; p < geometry_.participant_capacity; ++p) {
    ParticipantRecord& record = participant(p);
    if (record.state != static_cast<std::uint32_t>(ParticipantState::free)) continue;
    const ProcessIdentity self = ProcessIdentity::self();
    record = ParticipantRecord{};
    record.role = static_cast<std::uint32_t>(role);
    record.pid = self.pid;
    record.start_time = self.start_time;
    record.incarnation = ++h.incarnations;
    for (std::uint32_t lane = 0; lane < geometry_.lane_count; ++lane) {
      for (std::uint32_t s = 0; s < geometry_.slot_count; ++s)
        hold(p, lane, s).store(0, std::memory_order_relaxed);
    }
    record.state = static_cast<std::uint32_t>(ParticipantState::active);
    if (h.participants_used <= p) h.participants_used = p + 1;
    participant_index = p;
    return AttachOutcome::joined;
  }
  throw Error("topic '" + topic_ + "': all " + std::to_string(geometry_.participant_capacity) +
              " endpoint places are taken (raise max_endpoints)");
}

bool Channel::leave(std::uint32_t participant_index) noexcept {
  if (participant_index >= geometry_.participant_capacity) return false;
  auto guard = lock();
  if (!guard) return false;
  drop_participant_locked(participant_index);
  reap_locked();  // a crashed peer must not keep the segment alive
  if (active_count_locked() != 0) return false;
  header().closing.store(1, std::memory_order_release);
  return true;
}

// ---- locking and repair ----------------------------------------------------------------------

Result<Channel::Guard> Channel::lock() noexcept {
  SegmentHeader& h = header();
  if (h.magic.load(std::memory_order_acquire) != segment_magic || h.version != layout_version) {
    return Result<Guard>(error(Errc::corrupt));
  }
  // In a segment the lock word is anybody's to scribble on: lock_word() takes any value in
  // its stride (wait.hpp). On the heap (inproc) nobody else writes it.
  switch (lock_word(h.lock, lock_timeout, cross_process_, futex_scope_)) {
    case LockOutcome::acquired: break;
    case LockOutcome::taken_over:
      // Its holder died inside a critical section (or the word was scribbled over): what it
      // protects may be half written.
      repair_locked();
      break;
    case LockOutcome::timeout: return Result<Guard>(error(Errc::timeout));
  }
  return Guard(&h.lock, futex_scope_);
}

void Channel::repair_locked() noexcept {
  reap_locked();
  // The hold matrix is the ground truth (one word per participant and slot, so never half
  // written): free what is retired and unheld, and states that are no state at all.
  for (std::uint32_t lane = 0; lane < geometry_.lane_count; ++lane) {
    for (std::uint32_t s = 0; s < geometry_.slot_count; ++s) {
      if (state_of(lane, s).load() > state(SlotState::retired)) {
        free_slot_locked(lane, s);
      } else {
        free_if_unheld_locked(lane, s);
      }
    }
  }
}

std::size_t Channel::reap() noexcept {
  std::size_t dead = 0;
  {
    auto guard = lock();
    if (guard) dead = reap_locked();
  }
  if (dead != 0) wake_all();
  return dead;
}

std::size_t Channel::reap_locked() noexcept {
  if (!cross_process_) return 0;  // one process: whoever checks is alive
  std::size_t dead = 0;
  for (std::uint32_t p = 0; p < geometry_.participant_capacity; ++p) {
    const ParticipantRecord& record = participant(p);
    if (record.state != static_cast<std::uint32_t>(ParticipantState::active)) continue;
    if (record.pid == own_pid_) continue;
    if (ProcessIdentity{record.pid, record.start_time}.alive()) continue;
    drop_participant_locked(p);
    ++dead;
  }
  if (dead != 0) {
    for (std::uint32_t lane = 0; lane < geometry_.lane_count; ++lane) {
      lane_header(lane).released.fetch_add(1, std::memory_order_seq_cst);
      lane_header(lane).published.fetch_add(1, std::memory_order_seq_cst);
    }
  }
  return dead;
}

bool Channel::drop_participant_locked(std::uint32_t p) noexcept {
  ParticipantRecord& record = participant(p);
  if (record.state != static_cast<std::uint32_t>(ParticipantState::active)) return false;
  const bool requests = geometry_.pattern == static_cast<std::uint32_t>(Pattern::req_rep);
  for (std::uint32_t lane = 0; lane < geometry_.lane_count; ++lane) {
    for (std::uint32_t s = 0; s < geometry_.slot_count; ++s) {
      const SlotHeader& sh = slot(lane, s);
      hold(p, lane, s).store(0);  // it holds nothing any more
      const std::uint32_t st = state_of(lane, s).load();
      if (st == state(SlotState::loaned) && sh.owner == p) {
        free_slot_locked(lane, s);  // its loan: never visible to readers
      } else if (requests && st == state(SlotState::queued) && sh.peer == p) {
        retire_locked(lane, s);  // requests it sent and replies addressed to it: nobody to serve
      } else {
        free_if_unheld_locked(lane, s);  // retired slots only it held
      }
    }
  }
  record.state = static_cast<std::uint32_t>(ParticipantState::free);
  for (std::uint32_t lane = 0; lane < geometry_.lane_count; ++lane) {
    lane_header(lane).released.fetch_add(1, std::memory_order_seq_cst);
  }
  return true;
}

std::uint32_t Channel::count_role(Role role) noexcept {
  auto guard = lock();
  if (!guard) return 0;
  std::uint32_t count = 0;
  for (std::uint32_t p = 0; p < geometry_.participant_capacity; ++p) {
    const ParticipantRecord& record = participant(p);
    if (record.state == static_cast<std::uint32_t>(ParticipantState::active) &&
        record.role == static_cast<std::uint32_t>(role))
      ++count;
  }
  return count;
}

std::uint32_t Channel::active_count_locked() const noexcept {
  std::uint32_t count = 0;
  for (std::uint32_t p = 0; p < geometry_.participant_capacity; ++p) {
    if (participant(p).state == static_cast<std::uint32_t>(ParticipantState::active)) ++count;
  }
  return count;
}

// ---- addressing ------------------------------------------------------------------------------

// The number of holds on a slot: its hold-matrix column over the active participants.
// seq_cst loads: the freer's half of the Dekker hand-shake with lock-free readers (channel.hpp).
// Under the lock (participants_used only grows, at attach, under the lock). A participant's
// cells are zeroed when it joins and when it leaves or is reaped, so the whole column counts.
std::uint64_t Channel::holders(std::uint32_t lane, std::uint32_t s) const noexcept {
  std::uint64_t count = 0;
  const std::uint32_t used = std::min(header().participants_used, geometry_.participant_capacity);
  for (std::uint32_t p = 0; p < used; ++p) count += hold(p, lane, s).load();
  return count;
}

SlotView Channel::view_of(std::uint32_t lane, std::uint32_t index) const noexcept {
  const SlotHeader& sh = slot(lane, index);
  SlotView view;
  view.data = payload(lane, index);
  view.capacity = static_cast<std::size_t>(geometry_.message_size[lane]);
  view.size = static_cast<std::size_t>(size_of(lane, index).load(std::memory_order_relaxed));
  view.sequence = sequence_of(lane, index).load(std::memory_order_relaxed);
  view.publish_time_ns = sh.publish_time_ns;
  view.correlation = sh.correlation;
  view.origin = sh.peer;
  view.lane = lane;
  view.index = index;
  return view;
}

// Everything below trusts only geometry_; this checks what the slots claim before use.
bool Channel::check_lane_locked(std::uint32_t lane) const noexcept {
  for (std::uint32_t s = 0; s < geometry_.slot_count; ++s) {
    const SlotHeader& sh = slot(lane, s);
    const std::uint32_t st = state_of(lane, s).load(std::memory_order_acquire);
    if (st > state(SlotState::retired)) return false;
    if (st == state(SlotState::free)) continue;
    // Relaxed: a loaned slot's size may be stored right now by its owner's lock-free publish.
    const std::uint64_t size = size_of(lane, s).load(std::memory_order_relaxed);
    if (size > geometry_.message_size[lane]) return false;
    if (st == state(SlotState::loaned) && sh.owner >= geometry_.participant_capacity) return false;
    if (st != state(SlotState::loaned) && geometry_.frame && lane == 0) {
      if (size < sizeof(FrameHeader)) return false;
      const auto* frame = reinterpret_cast<const FrameHeader*>(payload(lane, s));
      if (frame->payload_size != size - sizeof(FrameHeader)) return false;
    }
  }
  return true;
}

bool Channel::valid_view(std::uint32_t p, const SlotView& view) const noexcept {
  return p < geometry_.participant_capacity && view.lane < geometry_.lane_count &&
         view.index < geometry_.slot_count;
}

std::uint32_t Channel::queued_count_locked(std::uint32_t lane) const noexcept {
  std::uint32_t count = 0;
  for (std::uint32_t s = 0; s < geometry_.slot_count; ++s) {
    if (state_of(lane, s).load(std::memory_order_acquire) == state(SlotState::queued)) ++count;
  }
  return count;
}

std::uint32_t Channel::oldest_queued_locked(std::uint32_t lane, bool unheld_only) const noexcept {
  std::uint32_t oldest = none;
  std::uint64_t oldest_sequence = 0;
  for (std::uint32_t s = 0; s < geometry_.slot_count; ++s) {
    if (state_of(lane, s).load(std::memory_order_acquire) != state(SlotState::queued)) continue;
    if (unheld_only && holders(lane, s) != 0) continue;
    const std::uint64_t sequence = sequence_of(lane, s).load(std::memory_order_relaxed);
    if (oldest == none || sequence < oldest_sequence) {
      oldest = s;
      oldest_sequence = sequence;
    }
  }
  return oldest;
}

// Only for slots no reader can hold: loaned ones, retired ones found unheld after retiring,
// and states that are garbage.
void Channel::free_slot_locked(std::uint32_t lane, std::uint32_t index) noexcept {
  SlotHeader& sh = slot(lane, index);
  sh.owner = none;
  size_of(lane, index).store(0, std::memory_order_relaxed);
  state_of(lane, index).store(state(SlotState::free));
  lane_header(lane).released.fetch_add(1, std::memory_order_seq_cst);
}

// Frees a retired slot nobody holds. The state is stored (retired) before the column is
// summed, both seq_cst, so a reader that announced its hold too late for the sum to see it
// is sure to see the slot retired or free and back off.
bool Channel::free_if_unheld_locked(std::uint32_t lane, std::uint32_t index) noexcept {
  if (state_of(lane, index).load() != state(SlotState::retired) || holders(lane, index) != 0) return false;
  free_slot_locked(lane, index);
  return true;
}

// Takes a slot out of the queue (queued -> retired) and frees it unless readers hold it.
// False when it was not queued any more (a puller claimed it first).
bool Channel::retire_locked(std::uint32_t lane, std::uint32_t index) noexcept {
  std::uint32_t expected = state(SlotState::queued);
  if (!state_of(lane, index).compare_exchange_strong(expected, state(SlotState::retired))) return false;
  free_if_unheld_locked(lane, index);
  return true;
}

// ---- the operations --------------------------------------------------------------------------

Result<SlotView> Channel::loan(std::uint32_t p, Lane lane_id, std::size_t size,
                               const WaitContext& wait) noexcept {
  const auto lane = static_cast<std::uint32_t>(lane_id);
  if (lane >= geometry_.lane_count || p >= geometry_.participant_capacity)
    return Result<SlotView>(error(Errc::closed));
  if (size > geometry_.message_size[lane]) return Result<SlotView>(error(Errc::too_large));
  LaneHeader& lh = lane_header(lane);
  // A keep_latest writer never waits for readers; replies always wait for a slot.
  const bool may_wait = lane == 1 || geometry_.policy == static_cast<std::uint32_t>(Policy::block);
  std::uint64_t dropped = 0;
  Clock::time_point deadline;  // fixed when we first have to wait
  bool deadline_set = false;
  for (;;) {
    if (wait.stop->load(std::memory_order_relaxed)) return Result<SlotView>(error(Errc::stopped));
    const std::uint32_t seen = lh.released.load(std::memory_order_acquire);
    {
      auto guard = lock();
      if (!guard) return Result<SlotView>(guard.error());
      if (!check_lane_locked(lane)) return Result<SlotView>(error(Errc::corrupt));
      auto find_free = [&] {
        for (std::uint32_t s = 0; s < geometry_.slot_count; ++s) {
          if (state_of(lane, s).load(std::memory_order_acquire) == state(SlotState::free)) return s;
        }
        return none;
      };
      if (!may_wait && geometry_.pattern == static_cast<std::uint32_t>(Pattern::pub_sub)) {
        // What the last lock-free publish left for us (see publish_lock_free): back to depth.
        SlotView trimmed;
        make_room_locked(lane, trimmed, geometry_.depth);
      }
      std::uint32_t chosen = find_free();
      while (chosen == none && !may_wait && queued_count_locked(lane) > 1) {
        // Every slot is queued or held: the oldest unheld queued message gives way. A reader
        // may grab it between the check and the retire: then it stays (retired) with that
        // reader and the next oldest is tried.
        const std::uint32_t oldest = oldest_queued_locked(lane, true);
        if (oldest == none) break;
        if (!retire_locked(lane, oldest)) continue;  // claimed by a puller meanwhile
        ++dropped;
        if (state_of(lane, oldest).load() == state(SlotState::free)) chosen = oldest;
      }
      if (chosen == none && reap_locked() != 0) chosen = find_free();
      if (chosen != none) {
        SlotHeader& sh = slot(lane, chosen);
        sh.owner = p;
        size_of(lane, chosen).store(size, std::memory_order_relaxed);
        sh.correlation = 0;
        sh.peer = none;
        sequence_of(lane, chosen).store(0, std::memory_order_relaxed);
        state_of(lane, chosen).store(state(SlotState::loaned), std::memory_order_release);
        SlotView view = view_of(lane, chosen);
        view.dropped = dropped;
        return view;
      }
    }
    if (!may_wait) return Result<SlotView>(error(Errc::would_block));
    if (!deadline_set) deadline = wait.deadline_now(), deadline_set = true;
    switch (wait_for_change(lh.released, lh.released_waiters, seen, deadline, slice_end(), wait.strategy,
                            *wait.stop, futex_scope_)) {
      case WaitOutcome::timeout: return Result<SlotView>(error(Errc::timeout));
      case WaitOutcome::stopped: return Result<SlotView>(error(Errc::stopped));
      case WaitOutcome::slice: reap(); break;
      case WaitOutcome::changed: break;
    }
  }
}

// Retires the oldest queued messages until at most `limit` are queued (Policy::block: or
// says to wait).
Channel::Room Channel::make_room_locked(std::uint32_t lane, SlotView& view, std::uint32_t limit) noexcept {
  const bool block = geometry_.policy == static_cast<std::uint32_t>(Policy::block);
  const bool pub_sub = geometry_.pattern == static_cast<std::uint32_t>(Pattern::pub_sub);
  while (queued_count_locked(lane) > limit) {
    const std::uint32_t oldest = oldest_queued_locked(lane, false);
    if (oldest == none) continue;  // a puller claimed the last one meanwhile: count again
    const std::uint64_t sequence = sequence_of(lane, oldest).load(std::memory_order_relaxed);
    if (block) {
      if (!pub_sub) return Room::wait;  // a work queue keeps every message
      // PUB-SUB: the oldest may go once every subscriber has taken it. A subscriber advances
      // its cursor (lock-free) before bumping `released`, which we wait on when it has not.
      for (std::uint32_t p = 0; p < geometry_.participant_capacity; ++p) {
        const ParticipantRecord& record = participant(p);
        if (record.state == static_cast<std::uint32_t>(ParticipantState::active) &&
            record.role == static_cast<std::uint32_t>(Role::subscriber) &&
            cursor_of(p).load(std::memory_order_acquire) <= sequence) {
          return Room::wait;
        }
      }
    }
    // Counted as dropped only if we, not a puller, took it out of the queue.
    if (retire_locked(lane, oldest) && !pub_sub) ++view.dropped;  // subscribers count their own skips
  }
  return Room::ready;
}

// Draws the next sequence for the slot at `index`, which becomes the head (see LaneHeader):
// the index is stored first, so a reader that acquires the sequence finds at least that
// index (a torn pair, writers racing, fails the reader's check). The slot is not queued yet:
// a reader that looks before `published` moves finds the head's check failing, and nothing
// newer than what is queued.
std::uint64_t Channel::advance_head(LaneHeader& lh, std::uint32_t index) noexcept {
  lh.head_index.store(index, std::memory_order_relaxed);
  return lh.last_sequence.fetch_add(1, std::memory_order_acq_rel) + 1;
}

// keep_latest, lane 0 of PUB-SUB and PUSH-PULL (see channel.hpp): the writer never waits and
// nothing but its own loaned slot changes, so no lock until the push-out (PUSH-PULL: after
// readers were woken; PUB-SUB: in the next loan).
Result<void> Channel::publish_lock_free(std::uint32_t p, SlotView& view, bool stamp) noexcept {
  constexpr std::uint32_t lane = 0;
  const SegmentHeader& h = header();
  if (h.magic.load(std::memory_order_relaxed) != segment_magic || h.version != layout_version) {
    return Result<void>(error(Errc::corrupt));
  }
  SlotHeader& sh = slot(lane, view.index);
  // Our loan: only we change it (a reaper frees it only once we are dead).
  if (state_of(lane, view.index).load(std::memory_order_acquire) != state(SlotState::loaned) ||
      sh.owner != p || view.size > geometry_.message_size[lane]) {
    return Result<void>(error(Errc::corrupt));
  }
  LaneHeader& lh = lane_header(lane);
  size_of(lane, view.index).store(view.size, std::memory_order_relaxed);
  sh.publish_time_ns = stamp ? clock_.now() : 0;
  // From here to the bump of `published`, the line readers poll is ours: keep it short.
  const std::uint64_t sequence = advance_head(lh, view.index);
  sequence_of(lane, view.index).store(sequence, std::memory_order_relaxed);
  // Release: a reader that sees `queued` sees everything written into the slot.
  state_of(lane, view.index).store(state(SlotState::queued), std::memory_order_release);
  view.sequence = sequence;
  lh.published.fetch_add(1, std::memory_order_seq_cst);
  wake_waiters(lh.published, lh.published_waiters, futex_scope_);
  // PUSH-PULL: push the oldest out only now, with readers already on their way (the
  // latency-critical part is over); until then the queue holds depth + 1 messages, which
  // readers cannot tell from a reader having been a moment faster.
  // PUB-SUB: a keep_latest subscriber only ever takes the newest message, so the older ones
  // matter only as slots for the next loan: the next loan pushes them out, in the critical
  // section it takes anyway (one locked section per message instead of two, and none
  // right after the publish, while readers take).
  if (geometry_.pattern != static_cast<std::uint32_t>(Pattern::pub_sub)) {
    if (auto guard = lock()) make_room_locked(lane, view, geometry_.depth);
  }
  return Result<void>();
}

Result<void> Channel::publish(std::uint32_t p, SlotView& view, const WaitContext& wait) noexcept {
  if (!valid_view(p, view)) return Result<void>(error(Errc::corrupt));
  const std::uint32_t lane = view.lane;
  LaneHeader& lh = lane_header(lane);
  const bool requests = geometry_.pattern == static_cast<std::uint32_t>(Pattern::req_rep);
  const bool block = geometry_.policy == static_cast<std::uint32_t>(Policy::block);
  if (!block && !requests && lane == 0) return publish_lock_free(p, view, wait.timestamps);
  Clock::time_point deadline;  // fixed when we first have to wait
  bool deadline_set = false;
  for (;;) {
    const std::uint32_t seen = lh.released.load(std::memory_order_acquire);
    bool queued = false;
    {
      auto guard = lock();
      if (!guard) return Result<void>(guard.error());
      SlotHeader& sh = slot(lane, view.index);
      if (state_of(lane, view.index).load() != state(SlotState::loaned) || sh.owner != p ||
          view.size > geometry_.message_size[lane]) {
        return Result<void>(error(Errc::corrupt));
      }
      // No check_lane_locked() here: loan() just checked, and nothing read below indexes
      // memory (counts and comparisons only), so a scribble in between cannot hurt.
      size_of(lane, view.index).store(view.size, std::memory_order_relaxed);
      Room room = Room::ready;
      if (lane == 1) {
        // A reply: addressed to a requester, which must still be the one that asked.
        const std::uint64_t destination = view.origin;
        const bool present =
            destination < geometry_.participant_capacity &&
            participant(static_cast<std::uint32_t>(destination)).state ==
                static_cast<std::uint32_t>(ParticipantState::active) &&
            participant(static_cast<std::uint32_t>(destination)).incarnation == (view.correlation >> 32);
        if (!present) {
          free_slot_locked(lane, view.index);
          ++view.dropped;
          return Result<void>();
        }
        sh.peer = static_cast<std::uint32_t>(destination);
        sh.correlation = view.correlation;
      } else {
        // Policy::block: wait for room before publishing (keep_latest trims after, below).
        if (block) room = make_room_locked(lane, view, geometry_.depth - 1);
        if (room == Room::ready && requests) {
          ParticipantRecord& self = participant(p);
          sh.peer = p;
          sh.correlation = (self.incarnation << 32) | (++self.requests & 0xffffffffULL);
          view.correlation = sh.correlation;
          view.origin = p;
        }
      }
      if (room == Room::ready) {
        sh.publish_time_ns = wait.timestamps ? clock_.now() : 0;
        const std::uint64_t sequence = advance_head(lh, view.index);
        sequence_of(lane, view.index).store(sequence, std::memory_order_relaxed);
        // Release: a reader that sees `queued` sees everything written into the slot.
        state_of(lane, view.index).store(state(SlotState::queued), std::memory_order_release);
        view.sequence = sequence;
        lh.published.fetch_add(1, std::memory_order_seq_cst);
        queued = true;
      }
    }
    if (queued) {
      wake_waiters(lh.published, lh.published_waiters, futex_scope_);
      if (!block && lane == 0) {
        // keep_latest requests: push the oldest out only now (as publish_lock_free does).
        auto guard = lock();
        if (guard) make_room_locked(lane, view, geometry_.depth);
      }
      return Result<void>();
    }
    // Policy::block and the queue is full: wait (outside the lock) for a reader to make room.
    if (!deadline_set) deadline = wait.deadline_now(), deadline_set = true;
    switch (wait_for_change(lh.released, lh.released_waiters, seen, deadline, slice_end(), wait.strategy,
                            *wait.stop, futex_scope_)) {
      case WaitOutcome::timeout: return Result<void>(error(Errc::timeout));
      case WaitOutcome::stopped: return Result<void>(error(Errc::stopped));
      case WaitOutcome::slice: reap(); break;
      case WaitOutcome::changed: break;
    }
  }
}

void Channel::discard(std::uint32_t p, const SlotView& view) noexcept {
  if (!valid_view(p, view)) return;
  {
    auto guard = lock();
    if (!guard) return;
    const SlotHeader& sh = slot(view.lane, view.index);
    if (state_of(view.lane, view.index).load() != state(SlotState::loaned) || sh.owner != p) return;
    free_slot_locked(view.lane, view.index);
  }
  wake_waiters(lane_header(view.lane).released, lane_header(view.lane).released_waiters, futex_scope_);
}

// REQ-REP only (under the lock): requests oldest first, replies by correlation.
std::uint32_t Channel::find_take_locked(std::uint32_t p, std::uint32_t lane,
                                        std::uint64_t correlation) noexcept {
  if (lane == 0) return oldest_queued_locked(lane, false);
  std::uint32_t found = none;
  for (std::uint32_t s = 0; s < geometry_.slot_count; ++s) {
    const SlotHeader& sh = slot(lane, s);
    if (state_of(lane, s).load() != state(SlotState::queued) || sh.peer != p) continue;
    if (sh.correlation == correlation) {
      found = s;
    } else if (sh.correlation < correlation) {
      retire_locked(lane, s);  // the answer to a request we gave up on
    }
  }
  return found;
}

// Gives back one hold of ours; false when we had none there. seq_cst: the reader's half of
// the hand-shake, as for taking.
bool Channel::unhold(std::uint32_t p, std::uint32_t lane, std::uint32_t s) noexcept {
  auto cell = hold(p, lane, s);
  std::uint32_t held = cell.load(std::memory_order_relaxed);
  do {
    if (held == 0) return false;  // not ours (or reclaimed): nothing to give back
  } while (!cell.compare_exchange_weak(held, held - 1, std::memory_order_seq_cst, std::memory_order_relaxed));
  return true;
}

// PUB-SUB and PUSH-PULL readers, without the lock (see channel.hpp), or with it (`locked`)
// after losing too many races. `freed`: a slot was freed on the way (wake waiting writers).
Channel::Take Channel::take_lock_free(std::uint32_t p, std::uint32_t lane, SlotView& view, bool& freed,
                                      bool locked, bool timed) noexcept {
  const bool pub_sub = geometry_.pattern == static_cast<std::uint32_t>(Pattern::pub_sub);
  const bool latest = pub_sub && geometry_.policy == static_cast<std::uint32_t>(Policy::keep_latest);
  // Backs out of a slot we announced a hold on but may not take. If it was retired meanwhile,
  // its freer may have counted our hold and left it to us: free it then, under the lock.
  auto back_out = [&](std::uint32_t s) {
    unhold(p, lane, s);
    if (state_of(lane, s).load() != state(SlotState::retired)) return;
    if (locked) {
      freed = free_if_unheld_locked(lane, s) || freed;
    } else if (auto guard = lock(); guard && free_if_unheld_locked(lane, s)) {
      freed = true;
    }
  };
  // What lock() checks for the locked paths (a read-only line: no cost in the hot path).
  if (header().magic.load(std::memory_order_relaxed) != segment_magic || header().version != layout_version) {
    return Take::corrupt;
  }
  // Announces our hold on slot `s` (chosen with `sequence`), re-checks it and hands it out.
  enum class Try { took, lost, corrupt };
  auto try_take = [&](std::uint32_t s, std::uint64_t sequence, std::uint64_t cursor) {
    // Announce, then re-check: still queued, still the message we chose (not a recycled slot).
    hold(p, lane, s).fetch_add(1, std::memory_order_seq_cst);
    // The receive time, for the endpoint's latency statistics. Read after the RMW (a locked
    // instruction waits for everything before it, so a clock read there, ~50 ns on this VM,
    // would delay it), where it overlaps the loads of the slot's lines below.
    const std::int64_t taken_at = timed ? clock_.now() : 0;
    if (state_of(lane, s).load() != state(SlotState::queued) ||
        sequence_of(lane, s).load(std::memory_order_acquire) != sequence) {
      back_out(s);
      return Try::lost;
    }
    // Held and queued: nobody recycles it now. A work item is claimed by exactly one puller.
    if (!pub_sub) {
      std::uint32_t expected = state(SlotState::queued);
      if (!state_of(lane, s).compare_exchange_strong(expected, state(SlotState::retired))) {
        back_out(s);  // another puller (or the writer, dropping it) was first
        return Try::lost;
      }
    }
    // Check what the slot claims before handing it out.
    const std::uint64_t size = size_of(lane, s).load(std::memory_order_relaxed);
    bool sane = size <= geometry_.message_size[lane];
    if (sane && geometry_.frame && lane == 0) {
      const auto* frame = reinterpret_cast<const FrameHeader*>(payload(lane, s));
      sane = size >= sizeof(FrameHeader) && frame->payload_size == size - sizeof(FrameHeader);
    }
    if (!sane) {
      back_out(s);
      return Try::corrupt;
    }
    view = view_of(lane, s);
    view.receive_time_ns = taken_at;
    if (pub_sub) {
      view.skipped = cursor != 0 && sequence > cursor ? sequence - cursor : 0;
      cursor_of(p).store(sequence + 1, std::memory_order_release);
    }
    return Try::took;
  };
  if (pub_sub) {
    // The head (see channel.hpp): nothing new, or straight to the newest message when that is
    // the one we want (keep_latest: always; block: when it is the next in order).
    const LaneHeader& lh = lane_header(lane);
    const std::uint64_t cursor = cursor_of(p).load(std::memory_order_relaxed);
    const std::uint64_t newest = lh.last_sequence.load(std::memory_order_acquire);
    if (newest == 0 || newest < cursor) return Take::empty;
    if (latest || newest == cursor) {
      const std::uint32_t s = lh.head_index.load(std::memory_order_relaxed);
      if (s < geometry_.slot_count) {
        // Its header and the message's first line, fetched while the hold's RMW waits.
        // (Measured: also prefetching our hold cell for writing makes it slower.)
        __builtin_prefetch(&slot(lane, s));
        __builtin_prefetch(payload(lane, s));
        switch (try_take(s, newest, cursor)) {
          case Try::took: return Take::took;
          case Try::corrupt: return Take::corrupt;
          case Try::lost: break;  // recycled or torn: scan
        }
      }
    }
  }
  // Under the lock only pullers can still move slots, and each claim shrinks the queue.
  for (int attempt = 0; locked || attempt < lock_free_attempts; ++attempt) {
    // PUB-SUB: the oldest not yet seen (block), or the newest (keep_latest). PUSH-PULL: the
    // oldest queued.
    const std::uint64_t cursor = pub_sub ? cursor_of(p).load(std::memory_order_relaxed) : 0;
    std::uint32_t found = none;
    std::uint64_t found_sequence = 0;
    for (std::uint32_t s = 0; s < geometry_.slot_count; ++s) {
      const std::uint32_t st = state_of(lane, s).load(std::memory_order_acquire);
      if (st > state(SlotState::retired)) return Take::corrupt;
      if (st != state(SlotState::queued)) continue;
      const std::uint64_t sequence = sequence_of(lane, s).load(std::memory_order_relaxed);
      if (sequence < cursor) continue;
      if (found == none || (latest ? sequence > found_sequence : sequence < found_sequence)) {
        found = s;
        found_sequence = sequence;
      }
    }
    if (found == none) return Take::empty;
    switch (try_take(found, found_sequence, cursor)) {
      case Try::took: return Take::took;
      case Try::corrupt: return Take::corrupt;
      case Try::lost: continue;
    }
  }
  return Take::contended;
}

Result<SlotView> Channel::take(std::uint32_t p, Lane lane_id, std::uint64_t correlation,
                               const WaitContext& wait) noexcept {
  const auto lane = static_cast<std::uint32_t>(lane_id);
  if (lane >= geometry_.lane_count || p >= geometry_.participant_capacity)
    return Result<SlotView>(error(Errc::closed));
  LaneHeader& lh = lane_header(lane);
  const bool pub_sub = geometry_.pattern == static_cast<std::uint32_t>(Pattern::pub_sub);
  const bool lock_free = geometry_.pattern != static_cast<std::uint32_t>(Pattern::req_rep);
  const bool timed =
      wait.timestamps && (wait.strategy != WaitStrategy::busy_poll || (busy_poll_takes_++ & 7u) == 0);
  for (;;) {
    if (wait.stop->load(std::memory_order_relaxed)) return Result<SlotView>(error(Errc::stopped));
    // Read before looking: a publish we miss below bumps it after this load, so the wait
    // returns at once (the publisher stores the slot state before bumping).
    const std::uint32_t seen = lh.published.load(std::memory_order_acquire);
    bool took = false;
    bool wake_writers = false;
    SlotView view;
    if (lock_free) {
      Take outcome = take_lock_free(p, lane, view, wake_writers, false, timed);
      if (outcome == Take::contended) {
        // Writers keep recycling slots under us: under the lock they cannot.
        auto guard = lock();
        if (!guard) return Result<SlotView>(guard.error());
        outcome = take_lock_free(p, lane, view, wake_writers, true, timed);
      }
      if (outcome == Take::corrupt) return Result<SlotView>(error(Errc::corrupt));
      took = outcome == Take::took;
      // A writer blocked on a full queue may go on: a subscriber moved its cursor past the
      // oldest, or a puller claimed one.
      if (took && (!pub_sub || geometry_.policy == static_cast<std::uint32_t>(Policy::block))) {
        lh.released.fetch_add(1, std::memory_order_seq_cst);
        wake_writers = true;
      }
    } else {
      auto guard = lock();
      if (!guard) return Result<SlotView>(guard.error());
      if (!check_lane_locked(lane)) return Result<SlotView>(error(Errc::corrupt));
      const std::uint32_t s = find_take_locked(p, lane, correlation);
      if (s != none) {
        hold(p, lane, s).fetch_add(1);
        view = view_of(lane, s);
        view.receive_time_ns = wait.timestamps ? clock_.now() : 0;
        state_of(lane, s).store(state(SlotState::retired));  // claimed: exactly one taker
        lh.released.fetch_add(1, std::memory_order_seq_cst);
        wake_writers = took = true;
      }
    }
    if (wake_writers) wake_waiters(lh.released, lh.released_waiters, futex_scope_);
    if (took) return view;
    switch (wait_for_change(lh.published, lh.published_waiters, seen, wait.deadline_now(),
                            Clock::time_point::max(), wait.strategy, *wait.stop, futex_scope_)) {
      case WaitOutcome::timeout: return Result<SlotView>(error(Errc::timeout));
      case WaitOutcome::stopped: return Result<SlotView>(error(Errc::stopped));
      case WaitOutcome::slice:
      case WaitOutcome::changed: break;
    }
  }
}

void Channel::release(std::uint32_t p, const SlotView& view) noexcept {
  if (!valid_view(p, view)) return;
  if (!unhold(p, view.lane, view.index)) return;
  // Still queued (the usual case for PUB-SUB): whoever retires it later frees it. Retired:
  // we may have been its last holder, then freeing it is ours (under the lock).
  if (state_of(view.lane, view.index).load() != state(SlotState::retired)) return;
  bool freed = false;
  {
    auto guard = lock();
    if (!guard) return;
    freed = free_if_unheld_locked(view.lane, view.index);
  }
  if (freed)
    wake_waiters(lane_header(view.lane).released, lane_header(view.lane).released_waiters, futex_scope_);
}

void Channel::withdraw(std::uint32_t p, std::uint64_t correlation) noexcept {
  if (p >= geometry_.participant_capacity) return;
  {
    auto guard = lock();
    if (!guard) return;
    for (std::uint32_t s = 0; s < geometry_.slot_count; ++s) {
      const SlotHeader& sh = slot(0, s);
      if (state_of(0, s).load() == state(SlotState::queued) && sh.peer == p &&
          sh.correlation == correlation) {
        retire_locked(0, s);
      }
    }
  }
  wake_waiters(lane_header(0).released, lane_header(0).released_waiters, futex_scope_);
}

void Channel::wake_all() noexcept {
  for (std::uint32_t lane = 0; lane < geometry_.lane_count; ++lane) {
    LaneHeader& lh = lane_header(lane);
    bump_and_wake(lh.published, lh.published_waiters, futex_scope_);
    bump_and_wake(lh.released, lh.released_waiters, futex_scope_);
  }
}

}  // namespace icom::internal
