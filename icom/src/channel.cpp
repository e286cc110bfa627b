#include "channel.hpp"

#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <cstring>
#include <ctime>
#include <limits>
#include <new>

#include "icom/error.hpp"
#include "icom/frame.hpp"
#include "wait.hpp"

namespace icom::internal {
namespace {

constexpr std::uint32_t none = std::numeric_limits<std::uint32_t>::max();
// A writer waiting for room re-checks for dead participants this often.
constexpr auto reap_interval = std::chrono::milliseconds(20);
// Nobody holds the lock longer than a few hundred nanoseconds; a lock that stays taken this
// long belongs to a stopped process or a scribbled-over segment.
constexpr time_t lock_timeout_seconds = 2;

std::int64_t monotonic_ns() noexcept {
  timespec now{};
  clock_gettime(CLOCK_MONOTONIC, &now);
  return static_cast<std::int64_t>(now.tv_sec) * 1'000'000'000 + now.tv_nsec;
}

std::uint32_t slot_state(const SlotHeader& slot) noexcept { return slot.state; }
constexpr std::uint32_t state(SlotState value) noexcept { return static_cast<std::uint32_t>(value); }

Clock::time_point slice_end() noexcept { return Clock::now() + reap_interval; }

}  // namespace

class Channel::Guard {
 public:
  explicit Guard(pthread_mutex_t* mutex) noexcept : mutex_(mutex) {}
  Guard(Guard&& other) noexcept : mutex_(std::exchange(other.mutex_, nullptr)) {}
  Guard& operator=(Guard&&) = delete;
  ~Guard() {
    if (mutex_) pthread_mutex_unlock(mutex_);
  }

 private:
  pthread_mutex_t* mutex_;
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
  offset += round_up(sizeof(std::uint32_t) * participant_capacity * lane_count * slot_count, cache_line);
  for (std::uint32_t lane = 0; lane < max_lanes; ++lane) {
    if (lane >= lane_count) {
      if (message_size[lane] != 0) return false;
      lane_offset[lane] = slot_stride[lane] = 0;
      continue;
    }
    if (message_size[lane] == 0 || message_size[lane] > max_message_bytes) return false;
    lane_offset[lane] = offset;
    slot_stride[lane] = sizeof(SlotHeader) + round_up(static_cast<std::size_t>(message_size[lane]), cache_line);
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
    out += std::string(what) + " " + std::to_string(theirs) + " (this endpoint: " + std::to_string(mine) + ")";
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

std::uint32_t Channel::initialise(std::byte* base, const Geometry& geometry, const TopicSpec& spec, Role role,
                                  bool cross_process) {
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

  pthread_mutexattr_t attributes;
  pthread_mutexattr_init(&attributes);
  pthread_mutexattr_setpshared(&attributes, cross_process ? PTHREAD_PROCESS_SHARED : PTHREAD_PROCESS_PRIVATE);
  pthread_mutexattr_setrobust(&attributes, PTHREAD_MUTEX_ROBUST);
  const int rc = pthread_mutex_init(&header->mutex, &attributes);
  pthread_mutexattr_destroy(&attributes);
  if (rc != 0) throw Error("topic '" + spec.identity + "': cannot initialise the segment's mutex: " + std::strerror(rc));

  for (std::uint32_t p = 0; p < geometry.participant_capacity; ++p) {
    ::new (static_cast<void*>(base + geometry.participants_offset + p * sizeof(ParticipantRecord))) ParticipantRecord{};
  }
  for (std::uint32_t lane = 0; lane < geometry.lane_count; ++lane) {
    std::byte* lane_base = base + geometry.lane_offset[lane];
    ::new (static_cast<void*>(lane_base)) LaneHeader{};
    for (std::uint32_t s = 0; s < geometry.slot_count; ++s) {
      ::new (static_cast<void*>(lane_base + sizeof(LaneHeader) + s * geometry.slot_stride[lane])) SlotHeader{};
    }
  }
  const ProcessIdentity self = ProcessIdentity::self();
  auto& creator = *reinterpret_cast<ParticipantRecord*>(base + geometry.participants_offset);
  creator.state = static_cast<std::uint32_t>(ParticipantState::active);
  creator.role = static_cast<std::uint32_t>(role);
  creator.pid = self.pid;
  creator.start_time = self.start_time;
  creator.incarnation = header->incarnations = 1;
  return 0;
}

void Channel::publish_ready(std::byte* base) noexcept {
  reinterpret_cast<SegmentHeader*>(base)->magic.store(segment_magic, std::memory_order_release);
}

Channel::Readiness Channel::readiness(const std::byte* base) noexcept {
  const std::uint64_t magic = reinterpret_cast<const SegmentHeader*>(base)->magic.load(std::memory_order_acquire);
  if (magic == segment_magic) return Readiness::ready;
  return magic == 0 ? Readiness::initialising : Readiness::corrupt;
}

Channel::Channel(std::byte* base, std::size_t size, std::string_view topic, std::string_view what, bool cross_process)
    : base_(base), topic_(topic), cross_process_(cross_process), own_pid_(::getpid()) {
  auto fail = [&](const std::string& why) {
    throw Error(std::string(what) + " of topic '" + topic_ + "' is corrupt or incompatible: " + why);
  };
  if (size < sizeof(SegmentHeader)) fail("shorter than its header");
  const SegmentHeader& h = header();
  if (h.magic.load(std::memory_order_acquire) != segment_magic) fail("bad magic");
  if (h.version != layout_version) fail("layout version " + std::to_string(h.version) + ", expected " + std::to_string(layout_version));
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
    fail("size " + std::to_string(size) + " does not match its layout (" + std::to_string(geometry_.total_size) + ")");
  }
}

Channel::AttachOutcome Channel::attach(const Geometry& wanted, const TopicSpec& spec, Role role,
                                       std::uint32_t& participant_index) {
  auto guard = lock();
  if (!guard) throw Error("topic '" + topic_ + "': cannot lock its segment (" + std::string(to_string(guard.error().code())) + ")");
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
    throw Error("topic '" + topic_ + "' carries '" + existing + "', not '" + spec.identity + "' (type mismatch)");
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
      for (std::uint32_t s = 0; s < geometry_.slot_count; ++s) hold(p, lane, s) = 0;
    }
    record.state = static_cast<std::uint32_t>(ParticipantState::active);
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
  int rc = pthread_mutex_trylock(&h.mutex);
  if (rc == EBUSY) {
    timespec deadline{};
    clock_gettime(CLOCK_REALTIME, &deadline);  // timedlock's clock
    deadline.tv_sec += lock_timeout_seconds;
    rc = pthread_mutex_timedlock(&h.mutex, &deadline);
  }
  if (rc == EOWNERDEAD) {
    // A participant died inside a critical section: its records may be half written.
    repair_locked();
    pthread_mutex_consistent(&h.mutex);
    rc = 0;
  }
  if (rc == ETIMEDOUT) return Result<Guard>(error(Errc::timeout));
  if (rc != 0) return Result<Guard>(error(Errc::corrupt));
  return Guard(&h.mutex);
}

void Channel::repair_locked() noexcept {
  reap_locked();
  // Recount the holders from the hold matrix, the ground truth.
  for (std::uint32_t lane = 0; lane < geometry_.lane_count; ++lane) {
    for (std::uint32_t s = 0; s < geometry_.slot_count; ++s) {
      std::uint32_t holders = 0;
      for (std::uint32_t p = 0; p < geometry_.participant_capacity; ++p) {
        if (participant(p).state == static_cast<std::uint32_t>(ParticipantState::active)) holders += hold(p, lane, s);
      }
      SlotHeader& sh = slot(lane, s);
      sh.holders = holders;
      if (slot_state(sh) == state(SlotState::retired) && holders == 0) free_slot_locked(lane, s);
      if (slot_state(sh) > state(SlotState::retired)) free_slot_locked(lane, s);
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
      SlotHeader& sh = slot(lane, s);
      std::uint32_t& held = hold(p, lane, s);
      sh.holders = sh.holders >= held ? sh.holders - held : 0;
      held = 0;
      const std::uint32_t st = slot_state(sh);
      const bool its_loan = st == state(SlotState::loaned) && sh.owner == p;
      // Requests it sent and replies addressed to it have nobody left to serve.
      const bool its_mail = requests && st == state(SlotState::queued) && sh.peer == p;
      if (its_loan || its_mail || (st == state(SlotState::retired) && sh.holders == 0)) free_slot_locked(lane, s);
    }
  }
  record.state = static_cast<std::uint32_t>(ParticipantState::free);
  for (std::uint32_t lane = 0; lane < geometry_.lane_count; ++lane) {
    lane_header(lane).released.fetch_add(1, std::memory_order_seq_cst);
  }
  return true;
}

std::uint32_t Channel::active_count_locked() const noexcept {
  std::uint32_t count = 0;
  for (std::uint32_t p = 0; p < geometry_.participant_capacity; ++p) {
    if (participant(p).state == static_cast<std::uint32_t>(ParticipantState::active)) ++count;
  }
  return count;
}

// ---- addressing ------------------------------------------------------------------------------

ParticipantRecord& Channel::participant(std::uint32_t index) const noexcept {
  return *reinterpret_cast<ParticipantRecord*>(base_ + geometry_.participants_offset + index * sizeof(ParticipantRecord));
}

std::uint32_t& Channel::hold(std::uint32_t p, std::uint32_t lane, std::uint32_t s) const noexcept {
  const std::size_t index = (static_cast<std::size_t>(p) * geometry_.lane_count + lane) * geometry_.slot_count + s;
  return *reinterpret_cast<std::uint32_t*>(base_ + geometry_.holds_offset + index * sizeof(std::uint32_t));
}

LaneHeader& Channel::lane_header(std::uint32_t lane) const noexcept {
  return *reinterpret_cast<LaneHeader*>(base_ + geometry_.lane_offset[lane]);
}

SlotHeader& Channel::slot(std::uint32_t lane, std::uint32_t index) const noexcept {
  return *reinterpret_cast<SlotHeader*>(base_ + geometry_.lane_offset[lane] + sizeof(LaneHeader) +
                                        index * geometry_.slot_stride[lane]);
}

std::byte* Channel::payload(std::uint32_t lane, std::uint32_t index) const noexcept {
  return reinterpret_cast<std::byte*>(&slot(lane, index)) + sizeof(SlotHeader);
}

SlotView Channel::view_of(std::uint32_t lane, std::uint32_t index) const noexcept {
  const SlotHeader& sh = slot(lane, index);
  SlotView view;
  view.data = payload(lane, index);
  view.capacity = static_cast<std::size_t>(geometry_.message_size[lane]);
  view.size = static_cast<std::size_t>(sh.size);
  view.sequence = sh.sequence;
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
    const std::uint32_t st = slot_state(sh);
    if (st > state(SlotState::retired)) return false;
    if (st == state(SlotState::free)) continue;
    if (sh.size > geometry_.message_size[lane]) return false;
    if (st == state(SlotState::loaned) && sh.owner >= geometry_.participant_capacity) return false;
    if (sh.holders > geometry_.participant_capacity * 65536u) return false;
    if (st != state(SlotState::loaned) && geometry_.frame && lane == 0) {
      if (sh.size < sizeof(FrameHeader)) return false;
      const auto* frame = reinterpret_cast<const FrameHeader*>(payload(lane, s));
      if (frame->payload_size != sh.size - sizeof(FrameHeader)) return false;
    }
  }
  return true;
}

bool Channel::valid_view(std::uint32_t p, const SlotView& view) const noexcept {
  return p < geometry_.participant_capacity && view.lane < geometry_.lane_count && view.index < geometry_.slot_count;
}

std::uint32_t Channel::queued_count_locked(std::uint32_t lane) const noexcept {
  std::uint32_t count = 0;
  for (std::uint32_t s = 0; s < geometry_.slot_count; ++s) {
    if (slot_state(slot(lane, s)) == state(SlotState::queued)) ++count;
  }
  return count;
}

std::uint32_t Channel::oldest_queued_locked(std::uint32_t lane, bool unheld_only) const noexcept {
  std::uint32_t oldest = none;
  for (std::uint32_t s = 0; s < geometry_.slot_count; ++s) {
    const SlotHeader& sh = slot(lane, s);
    if (slot_state(sh) != state(SlotState::queued) || (unheld_only && sh.holders != 0)) continue;
    if (oldest == none || sh.sequence < slot(lane, oldest).sequence) oldest = s;
  }
  return oldest;
}

void Channel::free_slot_locked(std::uint32_t lane, std::uint32_t index) noexcept {
  SlotHeader& sh = slot(lane, index);
  sh.state = state(SlotState::free);
  sh.owner = none;
  sh.holders = 0;
  sh.size = 0;
  lane_header(lane).released.fetch_add(1, std::memory_order_seq_cst);
}

void Channel::retire_locked(std::uint32_t lane, std::uint32_t index) noexcept {
  if (slot(lane, index).holders == 0) {
    free_slot_locked(lane, index);
  } else {
    slot(lane, index).state = state(SlotState::retired);
  }
}

// ---- the operations --------------------------------------------------------------------------

Result<SlotView> Channel::loan(std::uint32_t p, Lane lane_id, std::size_t size, const WaitContext& wait) noexcept {
  const auto lane = static_cast<std::uint32_t>(lane_id);
  if (lane >= geometry_.lane_count || p >= geometry_.participant_capacity) return Result<SlotView>(error(Errc::closed));
  if (size > geometry_.message_size[lane]) return Result<SlotView>(error(Errc::too_large));
  LaneHeader& lh = lane_header(lane);
  // A keep_latest writer never waits for readers; replies always wait for a slot.
  const bool may_wait = lane == 1 || geometry_.policy == static_cast<std::uint32_t>(Policy::block);
  std::uint64_t dropped = 0;
  for (;;) {
    if (wait.stop->load(std::memory_order_relaxed)) return Result<SlotView>(error(Errc::stopped));
    const std::uint32_t seen = lh.released.load(std::memory_order_acquire);
    {
      auto guard = lock();
      if (!guard) return Result<SlotView>(guard.error());
      if (!check_lane_locked(lane)) return Result<SlotView>(error(Errc::corrupt));
      auto find_free = [&] {
        for (std::uint32_t s = 0; s < geometry_.slot_count; ++s) {
          if (slot_state(slot(lane, s)) == state(SlotState::free)) return s;
        }
        return none;
      };
      std::uint32_t chosen = find_free();
      if (chosen == none && !may_wait && queued_count_locked(lane) > 1) {
        // Every slot is queued or held: the oldest unheld queued message gives way.
        chosen = oldest_queued_locked(lane, true);
        if (chosen != none) {
          free_slot_locked(lane, chosen);
          ++dropped;
        }
      }
      if (chosen == none && reap_locked() != 0) chosen = find_free();
      if (chosen != none) {
        SlotHeader& sh = slot(lane, chosen);
        sh.state = state(SlotState::loaned);
        sh.owner = p;
        sh.holders = 0;
        sh.size = size;
        sh.sequence = 0;
        sh.correlation = 0;
        sh.peer = none;
        SlotView view = view_of(lane, chosen);
        view.dropped = dropped;
        return view;
      }
    }
    if (!may_wait) return Result<SlotView>(error(Errc::would_block));
    switch (wait_for_change(lh.released, lh.released_waiters, seen, wait.deadline, slice_end(), wait.strategy, *wait.stop)) {
      case WaitOutcome::timeout: return Result<SlotView>(error(Errc::timeout));
      case WaitOutcome::stopped: return Result<SlotView>(error(Errc::stopped));
      case WaitOutcome::slice: reap(); break;
      case WaitOutcome::changed: break;
    }
  }
}

Channel::Room Channel::make_room_locked(std::uint32_t lane, SlotView& view) noexcept {
  const bool block = geometry_.policy == static_cast<std::uint32_t>(Policy::block);
  const bool pub_sub = geometry_.pattern == static_cast<std::uint32_t>(Pattern::pub_sub);
  while (queued_count_locked(lane) >= geometry_.depth) {
    const std::uint32_t oldest = oldest_queued_locked(lane, false);
    if (oldest == none) return Room::corrupt;
    const std::uint64_t sequence = slot(lane, oldest).sequence;
    if (block) {
      if (!pub_sub) return Room::wait;  // a work queue keeps every message
      // PUB-SUB: the oldest may go once every subscriber has taken it.
      for (std::uint32_t p = 0; p < geometry_.participant_capacity; ++p) {
        const ParticipantRecord& record = participant(p);
        if (record.state == static_cast<std::uint32_t>(ParticipantState::active) &&
            record.role == static_cast<std::uint32_t>(Role::subscriber) && record.cursor <= sequence) {
          return Room::wait;
        }
      }
    } else if (!pub_sub) {
      ++view.dropped;  // an unclaimed work item is lost; subscribers count their own skips
    }
    retire_locked(lane, oldest);
  }
  return Room::ready;
}

Result<void> Channel::publish(std::uint32_t p, SlotView& view, const WaitContext& wait) noexcept {
  if (!valid_view(p, view)) return Result<void>(error(Errc::corrupt));
  const std::uint32_t lane = view.lane;
  LaneHeader& lh = lane_header(lane);
  const bool requests = geometry_.pattern == static_cast<std::uint32_t>(Pattern::req_rep);
  for (;;) {
    const std::uint32_t seen = lh.released.load(std::memory_order_acquire);
    bool queued = false;
    {
      auto guard = lock();
      if (!guard) return Result<void>(guard.error());
      SlotHeader& sh = slot(lane, view.index);
      if (slot_state(sh) != state(SlotState::loaned) || sh.owner != p || view.size > geometry_.message_size[lane]) {
        return Result<void>(error(Errc::corrupt));
      }
      if (!check_lane_locked(lane)) return Result<void>(error(Errc::corrupt));
      sh.size = view.size;
      Room room = Room::ready;
      if (lane == 1) {
        // A reply: addressed to a requester, which must still be the one that asked.
        const std::uint64_t destination = view.origin;
        const bool present = destination < geometry_.participant_capacity &&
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
        room = make_room_locked(lane, view);
        if (room == Room::corrupt) return Result<void>(error(Errc::corrupt));
        if (room == Room::ready && requests) {
          ParticipantRecord& self = participant(p);
          sh.peer = p;
          sh.correlation = (self.incarnation << 32) | (++self.requests & 0xffffffffULL);
          view.correlation = sh.correlation;
          view.origin = p;
        }
      }
      if (room == Room::ready) {
        sh.sequence = ++lh.last_sequence;
        sh.publish_time_ns = monotonic_ns();
        sh.state = state(SlotState::queued);
        view.sequence = sh.sequence;
        lh.published.fetch_add(1, std::memory_order_seq_cst);
        queued = true;
      }
    }
    if (queued) {
      wake_waiters(lh.published, lh.published_waiters);
      return Result<void>();
    }
    // Policy::block and the queue is full: wait (outside the lock) for a reader to make room.
    switch (wait_for_change(lh.released, lh.released_waiters, seen, wait.deadline, slice_end(), wait.strategy, *wait.stop)) {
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
    if (slot_state(sh) != state(SlotState::loaned) || sh.owner != p) return;
    free_slot_locked(view.lane, view.index);
  }
  wake_waiters(lane_header(view.lane).released, lane_header(view.lane).released_waiters);
}

std::uint32_t Channel::find_take_locked(std::uint32_t p, std::uint32_t lane, std::uint64_t correlation) noexcept {
  std::uint32_t found = none;
  if (lane == 1) {
    for (std::uint32_t s = 0; s < geometry_.slot_count; ++s) {
      const SlotHeader& sh = slot(lane, s);
      if (slot_state(sh) != state(SlotState::queued) || sh.peer != p) continue;
      if (sh.correlation == correlation) {
        found = s;
      } else if (sh.correlation < correlation) {
        free_slot_locked(lane, s);  // the answer to a request we gave up on
      }
    }
    return found;
  }
  if (geometry_.pattern != static_cast<std::uint32_t>(Pattern::pub_sub)) return oldest_queued_locked(lane, false);
  // PUB-SUB: the oldest not yet seen (block), or the newest (keep_latest).
  const std::uint64_t cursor = participant(p).cursor;
  const bool latest = geometry_.policy == static_cast<std::uint32_t>(Policy::keep_latest);
  for (std::uint32_t s = 0; s < geometry_.slot_count; ++s) {
    const SlotHeader& sh = slot(lane, s);
    if (slot_state(sh) != state(SlotState::queued) || sh.sequence < cursor) continue;
    if (found == none || (latest ? sh.sequence > slot(lane, found).sequence : sh.sequence < slot(lane, found).sequence)) {
      found = s;
    }
  }
  return found;
}

Result<SlotView> Channel::take(std::uint32_t p, Lane lane_id, std::uint64_t correlation, const WaitContext& wait) noexcept {
  const auto lane = static_cast<std::uint32_t>(lane_id);
  if (lane >= geometry_.lane_count || p >= geometry_.participant_capacity) return Result<SlotView>(error(Errc::closed));
  LaneHeader& lh = lane_header(lane);
  const bool pub_sub = geometry_.pattern == static_cast<std::uint32_t>(Pattern::pub_sub);
  for (;;) {
    if (wait.stop->load(std::memory_order_relaxed)) return Result<SlotView>(error(Errc::stopped));
    const std::uint32_t seen = lh.published.load(std::memory_order_acquire);
    bool took = false;
    SlotView view;
    {
      auto guard = lock();
      if (!guard) return Result<SlotView>(guard.error());
      if (!check_lane_locked(lane)) return Result<SlotView>(error(Errc::corrupt));
      const std::uint32_t s = find_take_locked(p, lane, correlation);
      if (s != none) {
        SlotHeader& sh = slot(lane, s);
        ++hold(p, lane, s);
        ++sh.holders;
        view = view_of(lane, s);
        if (pub_sub) {
          ParticipantRecord& record = participant(p);
          view.skipped = record.cursor != 0 && sh.sequence > record.cursor ? sh.sequence - record.cursor : 0;
          record.cursor = sh.sequence + 1;
          if (geometry_.policy == static_cast<std::uint32_t>(Policy::block)) {
            lh.released.fetch_add(1, std::memory_order_seq_cst);  // a blocked writer may go on
          }
        } else {
          sh.state = state(SlotState::retired);  // claimed: exactly one taker
          lh.released.fetch_add(1, std::memory_order_seq_cst);
        }
        took = true;
      }
    }
    if (took) {
      wake_waiters(lh.released, lh.released_waiters);
      return view;
    }
    switch (wait_for_change(lh.published, lh.published_waiters, seen, wait.deadline, Clock::time_point::max(),
                            wait.strategy, *wait.stop)) {
      case WaitOutcome::timeout: return Result<SlotView>(error(Errc::timeout));
      case WaitOutcome::stopped: return Result<SlotView>(error(Errc::stopped));
      case WaitOutcome::slice:
      case WaitOutcome::changed: break;
    }
  }
}

void Channel::release(std::uint32_t p, const SlotView& view) noexcept {
  if (!valid_view(p, view)) return;
  bool freed = false;
  {
    auto guard = lock();
    if (!guard) return;
    std::uint32_t& held = hold(p, view.lane, view.index);
    if (held == 0) return;  // not ours (or reclaimed): nothing to give back
    --held;
    SlotHeader& sh = slot(view.lane, view.index);
    if (sh.holders > 0) --sh.holders;
    if (slot_state(sh) == state(SlotState::retired) && sh.holders == 0) {
      free_slot_locked(view.lane, view.index);
      freed = true;
    }
  }
  if (freed) wake_waiters(lane_header(view.lane).released, lane_header(view.lane).released_waiters);
}

void Channel::withdraw(std::uint32_t p, std::uint64_t correlation) noexcept {
  if (p >= geometry_.participant_capacity) return;
  {
    auto guard = lock();
    if (!guard) return;
    for (std::uint32_t s = 0; s < geometry_.slot_count; ++s) {
      const SlotHeader& sh = slot(0, s);
      if (slot_state(sh) == state(SlotState::queued) && sh.peer == p && sh.correlation == correlation) {
        free_slot_locked(0, s);
      }
    }
  }
  wake_waiters(lane_header(0).released, lane_header(0).released_waiters);
}

void Channel::wake_all() noexcept {
  for (std::uint32_t lane = 0; lane < geometry_.lane_count; ++lane) {
    LaneHeader& lh = lane_header(lane);
    bump_and_wake(lh.published, lh.published_waiters);
    bump_and_wake(lh.released, lh.released_waiters);
  }
}

}  // namespace icom::internal
