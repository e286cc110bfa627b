#pragma once
/// @file topic_transport.hpp
/// @brief Internal: the untyped interface every transport implements (inproc, shm, later
/// DDS). Endpoints, loans and samples are thin typed wrappers around it.
///
/// Not part of the stable API: included by the public headers because the endpoint
/// templates call it.

#include <chrono>
#include <cstddef>
#include <cstdint>
#include <cstring>
#include <functional>
#include <string>
#include <string_view>

#include "icom/frame.hpp"
#include "icom/result.hpp"
#include "icom/statistics.hpp"
#include "icom/topic_options.hpp"

namespace icom::internal {

using Clock = std::chrono::steady_clock;

/// A topic has one lane (PUB-SUB, PUSH-PULL) or two (REQ-REP: requests, then replies).
enum class Lane : std::uint32_t { primary = 0, reply = 1 };

/// What an endpoint is; the transport needs it for the pattern's bookkeeping.
enum class Role : std::uint32_t { writer = 1, subscriber = 2, puller = 3, requester = 4, replier = 5 };

struct TypeOps;  // icom/internal/type_ops.hpp

/// The message type(s) of a topic as the transport sees them: a name and message sizes.
struct TopicSpec {
  std::string identity;                  ///< type name(s), e.g. "Pose" or "Query -> Answer"
  std::size_t message_size[2] = {0, 0};  ///< largest message per lane, bytes
  bool frame = false;                    ///< lane 0 carries FrameHeader + payload
  /// Per lane: the generated (IDL) type it carries, null for other structs and frames; what
  /// its slots then hold is documented in icom/internal/type_ops.hpp.
  const TypeOps* ops[2] = {nullptr, nullptr};
};

/// A slot owned by one endpoint: loaned for writing, or received for reading.
struct SlotView {
  std::byte* data = nullptr;         ///< message bytes, 64-byte aligned
  std::size_t capacity = 0;          ///< bytes available at data
  std::size_t size = 0;              ///< bytes of the message
  std::uint64_t sequence = 0;        ///< per-lane publish order, from 1
  std::int64_t publish_time_ns = 0;  ///< CLOCK_MONOTONIC at publish
  std::int64_t receive_time_ns = 0;  ///< reader (inproc, shm): CLOCK_MONOTONIC when it was taken
  std::uint64_t correlation = 0;     ///< REQ-REP: pairs a reply with its request
  std::uint64_t origin = 0;          ///< REQ-REP: the requester's return address
  std::uint64_t skipped = 0;         ///< reader: messages skipped to reach this one
  std::uint64_t dropped = 0;         ///< writer: queued messages pushed out to make room
  std::uint32_t lane = 0;
  std::uint32_t index = 0;  ///< the transport's handle of the slot
};

/// @brief The untyped transport of one endpoint on one topic.
///
/// Thread-safety: close(), closed() and statistics() are thread-safe; the rest is called by
/// the owning endpoint's thread and by its loans and samples (release/discard may run on
/// any thread, never concurrently for the same slot).
class TopicTransport {
 public:
  virtual ~TopicTransport() = default;
  TopicTransport() = default;
  TopicTransport(const TopicTransport&) = delete;
  TopicTransport& operator=(const TopicTransport&) = delete;

  virtual const TopicOptions& options() const noexcept = 0;

  /// A writable slot of `size` bytes (waits up to block_timeout under Policy::block).
  virtual Result<SlotView> loan(Lane lane, std::size_t size) noexcept = 0;
  /// Publishes a loaned slot (requests: stamps origin and correlation into `slot`).
  /// Consumes the loan whether or not it succeeds.
  virtual Result<void> publish(SlotView& slot) noexcept = 0;
  /// Gives back an unpublished loan.
  virtual void discard(SlotView& slot) noexcept = 0;
  /// The next message for this endpoint; on Lane::reply only the one carrying
  /// `correlation`. A deadline in the past polls once.
  virtual Result<SlotView> receive(Lane lane, std::uint64_t correlation,
                                   Clock::time_point deadline) noexcept = 0;
  /// Gives back a received slot.
  virtual void release(SlotView& slot) noexcept = 0;
  /// Gives back a received slot whose message the endpoint could not read (a generated type's
  /// CDR that does not decode): counted in `dropped` and logged with `why`.
  virtual void refuse(SlotView& slot, std::string_view why) noexcept {
    (void)why;
    release(slot);
  }
  /// A requester that gave up on `correlation`: takes back its request if still queued.
  virtual void withdraw(std::uint64_t correlation) noexcept = 0;

  /// Wakes every wait of this endpoint; later calls return Errc::stopped.
  virtual void close() noexcept = 0;
  virtual bool closed() const noexcept = 0;
  virtual EndpointStatistics statistics() const noexcept = 0;

  // Last in the table: the slots before it keep their places of earlier builds.
  /// Hands every message received from now on (and those already received) to `handler`,
  /// run in a thread of the transport's own, instead of receive(); the handler owns the slot
  /// (release() it). False where the transport has no thread of its own (inproc, shm). See
  /// ReaderEndpoint::on_message. @throws Error when a handler is set already.
  virtual bool set_handler(std::function<void(const SlotView&)> handler) {
    (void)handler;
    return false;
  }
  /// Copies a message from the caller's memory and publishes it (the writer endpoint's
  /// copying publish()): frames `*header` (its payload_size replaced by `size`) followed by
  /// the `size` payload bytes at `data`; structs (`header` null) the `size` bytes at `data`.
  /// The default loans a slot, copies into it and publishes it; a transport that serialises
  /// anyway (DDS) writes straight from the caller's bytes instead, with the same checks.
  virtual Result<void> publish_copy(Lane lane, const FrameHeader* header, const void* data,
                                    std::size_t size) noexcept {
    const std::size_t header_size = header != nullptr ? sizeof(FrameHeader) : 0;
    auto slot = loan(lane, header_size + size);
    if (!slot) return Result<void>(slot.error());
    if (header != nullptr) {
      FrameHeader copy = *header;
      copy.payload_size = size;
      std::memcpy(slot->data, &copy, sizeof copy);
    }
    if (size != 0) std::memcpy(slot->data + header_size, data, size);
    return publish(*slot);
  }
  /// A writer's readers now: the endpoints its messages can reach (inproc, shm: the readers
  /// attached to the channel; DDS PUB-SUB: the matched readers; DDS PUSH-PULL: the icom
  /// pullers it routes to, matched for match_grace). 0 for readers. Called by the owning
  /// endpoint's thread (WriterEndpoint::wait_for_readers).
  virtual std::size_t readers() noexcept { return 0; }
};

/// Deadline `timeout` from now, saturating instead of overflowing.
inline Clock::time_point deadline_after(std::chrono::nanoseconds timeout) noexcept {
  const auto now = Clock::now();
  if (timeout <= std::chrono::nanoseconds::zero()) return now;
  if (timeout >= Clock::time_point::max() - now) return Clock::time_point::max();
  return now + std::chrono::duration_cast<Clock::duration>(timeout);
}

}  // namespace icom::internal
