#pragma once
// The memory layout of one topic, byte for byte what every participant maps: a header, a
// participant table, a hold matrix and one or two lanes of slots. The inproc transport puts
// the same layout on the heap, so both zero-copy transports run the same protocol (channel.cpp).
//
//   SegmentHeader | ParticipantRecord × P | holds[lanes][slots][P] (uint32, columns line-padded) |
//   lane 0: LaneHeader, (SlotHeader + message) × slots | lane 1 (REQ-REP replies) ...
//
// Only the header's geometry is trusted, and only after validation, and it is copied into
// process-local memory (Geometry) at attach: nothing read later from the segment can make
// us index outside it.
//
// Layout 2 (lock-free readers, see channel.hpp): slot states, sequences, hold cells and
// subscriber cursors are accessed atomically (std::atomic_ref) because readers take and
// release without the mutex; the hold matrix is the only count of holders (SlotHeader's
// old `holders` field is unused), each slot's column has its own cache line(s), and a
// lane's `published` word (polled by readers) and `released` word (polled by writers) sit
// on separate cache lines.
//
// Layout 4: the lock is a futex word holding its holder's thread id (wait.hpp), not a robust
// pthread mutex, whose state glibc trusts (a scribbled one aborted every process).
//
// Layout 3 (lock-free keep_latest publish, see channel.hpp): a lane's first cache line also
// carries the head (the slot of the newest publish, and the sequence counter), so a polling
// subscriber finds the newest message without scanning the slot table, and of the lane
// header a publish writes only the line readers poll, with two atomic read-modify-writes
// (sequence drawn, `published` bumped) close together. (Measured: a head on a line of its own, which spinning
// readers poll instead, costs more: a read-modify-write of a line a reader spins on is what
// is expensive, and the head needs one to stay monotonic with several lock-free writers.)

#include <atomic>
#include <cstddef>
#include <cstdint>
#include <string>

namespace icom::internal {

inline constexpr std::uint64_t segment_magic = 0x314745534d4f4349ULL;  // "ICOMSEG1"
inline constexpr std::uint32_t layout_version = 4;
inline constexpr std::size_t identity_capacity = 128;
inline constexpr std::uint32_t max_lanes = 2;
inline constexpr std::size_t cache_line = 64;

// Bounds on what a header may claim; larger values are treated as corruption.
inline constexpr std::uint32_t max_depth = 1024;
inline constexpr std::uint32_t max_slot_count = 4096;
inline constexpr std::uint32_t max_participant_count = 1024;
inline constexpr std::uint64_t max_message_bytes = 1ULL << 36;

enum class SlotState : std::uint32_t {
  free = 0,     // nobody uses it
  loaned = 1,   // a writer fills it (owner)
  queued = 2,   // published, waiting in the queue (readers may also hold it)
  retired = 3,  // out of the queue, still held by readers; free when the last lets go
};

enum class ParticipantState : std::uint32_t { free = 0, active = 1 };

static_assert(std::atomic<std::uint32_t>::is_always_lock_free && sizeof(std::atomic<std::uint32_t>) == 4);
static_assert(std::atomic<std::uint64_t>::is_always_lock_free && sizeof(std::atomic<std::uint64_t>) == 8);

struct alignas(cache_line) SegmentHeader {
  std::atomic<std::uint64_t> magic;  // stored last by the creator (release): the segment is ready
  std::uint32_t version;
  std::uint32_t layout_hash;
  std::uint64_t total_size;
  std::uint32_t pattern;
  std::uint32_t policy;
  std::uint32_t depth;
  std::uint32_t slot_count;
  std::uint32_t participant_capacity;
  std::uint32_t lane_count;
  std::uint32_t frame;
  std::uint32_t reserved;
  std::uint64_t message_size[max_lanes];
  std::uint64_t identity_hash;
  char identity[identity_capacity];
  std::atomic<std::uint32_t> closing;  // set (under the lock) by whoever unlinks the segment
  std::uint32_t participants_used;     // highest participant index joined + 1; under the lock, clamped on use
  std::uint64_t incarnations;          // participants ever joined; under the lock
  // The lock (futex word, see lock_word() in wait.hpp): 0 free, else the holder's thread id
  // (| lock_waiters_bit while others sleep). Until layout 3 a robust pthread mutex, whose
  // scribbled state made glibc abort every locker.
  std::atomic<std::uint32_t> lock;
  std::uint32_t lock_reserved;
};

struct alignas(cache_line) ParticipantRecord {
  std::uint32_t state;  // ParticipantState
  std::uint32_t role;
  std::int32_t pid;
  std::uint32_t reserved;
  std::uint64_t start_time;   // /proc/<pid>/stat starttime: tells a reused pid apart
  std::uint64_t incarnation;  // unique per join; high half of REQ-REP correlation ids
  std::uint64_t cursor;       // PUB-SUB subscriber: next sequence wanted (0: anything queued); atomic_ref
  std::uint64_t requests;     // REQ-REP requester: low half of correlation ids
};

struct alignas(cache_line) LaneHeader {
  // First cache line: what readers poll, written only by publishers (and by readers going to
  // sleep). Kept apart from `released` so freeing a slot does not disturb polling readers.
  std::atomic<std::uint32_t> published;  // futex word: +1 per publish (readers wait on it)
  std::atomic<std::uint32_t> published_waiters;
  // The head: the slot of the newest publish, stored just before its sequence is drawn (a
  // fetch_add of `last_sequence`). A hint: a reader takes that slot only after checking
  // (hold announced) that it is queued with sequence `last_sequence`, else it scans.
  std::atomic<std::uint32_t> head_index;
  std::uint32_t reserved;
  std::atomic<std::uint64_t> last_sequence;  // the last sequence handed out
  // Second cache line: what writers waiting for room poll.
  alignas(
      cache_line) std::atomic<std::uint32_t> released;  // futex word: +1 when a slot or queue room frees up
  std::atomic<std::uint32_t> released_waiters;
};

// `state` and `sequence` are read by lock-free readers: always accessed through atomic_ref.
// The rest is written while the slot is free or loaned (under the lock, or by its owner in a
// lock-free publish) and read after an acquire load of `state` saw it queued; `size` is also
// read under the lock while loaned (checks), so it too goes through atomic_ref.
struct alignas(cache_line) SlotHeader {
  std::uint32_t state;     // SlotState (atomic_ref)
  std::uint32_t owner;     // participant that loaned it (state loaned)
  std::uint32_t holders;   // unused since layout 2: the hold matrix' column is the count
  std::uint32_t peer;      // REQ-REP: requester of a request / destination of a reply
  std::uint64_t sequence;  // atomic_ref
  std::uint64_t size;
  std::uint64_t correlation;
  std::int64_t publish_time_ns;
};

inline constexpr std::uint32_t layout_hash =
    static_cast<std::uint32_t>(sizeof(SegmentHeader) * 1000003u + sizeof(ParticipantRecord) * 10007u +
                               sizeof(LaneHeader) * 101u + sizeof(SlotHeader));

// The shape of a topic, process-local. derive() computes the offsets.
struct Geometry {
  std::uint32_t pattern = 0;
  std::uint32_t policy = 0;
  std::uint32_t depth = 0;
  std::uint32_t slot_count = 0;
  std::uint32_t participant_capacity = 0;
  std::uint32_t lane_count = 0;
  bool frame = false;
  std::uint64_t message_size[max_lanes] = {0, 0};

  std::size_t participants_offset = 0;
  std::size_t holds_offset = 0;
  std::size_t hold_stride = 0;  // bytes per slot column of the hold matrix (cache-line multiple)
  std::size_t lane_offset[max_lanes] = {0, 0};
  std::size_t slot_stride[max_lanes] = {0, 0};
  std::size_t total_size = 0;

  // Computes the offsets; false when a count or size is outside its bounds.
  bool derive() noexcept;
  // Empty when `other` describes the same topic shape, else what differs, for a message.
  std::string mismatch(const Geometry& other) const;
};

constexpr std::size_t round_up(std::size_t value, std::size_t alignment) noexcept {
  return (value + alignment - 1) / alignment * alignment;
}

// FNV-1a, for identities and names.
constexpr std::uint64_t fnv1a(const char* data, std::size_t size) noexcept {
  std::uint64_t hash = 0xcbf29ce484222325ULL;
  for (std::size_t i = 0; i < size; ++i) {
    hash ^= static_cast<unsigned char>(data[i]);
    hash *= 0x100000001b3ULL;
  }
  return hash;
}

}  // namespace icom::internal
