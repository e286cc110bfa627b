#pragma once
// DdsTransport: TopicTransport over Eclipse Cyclone DDS (C API), by deep copy.
//
// Wire: every icom topic is one DDS topic `<prefix><name>` (REQ-REP: `<prefix><name>/request`
// and `<prefix><name>/reply`) in the wire format the endpoint chose once (dds/wire_format.hpp:
// icom's envelope, `icom/<name>`, or the ROS 2 image, `rt/<name>`), which writes and decodes
// every sample; the rest (slots, routing, waiting, statistics) is this class's, for all formats.
// Waiting: a DATA_AVAILABLE listener bumps a word the reader thread spins or sleeps on (one
// futex wake, no lock shared with Cyclone's receive thread); see DdsTransport::receive. With
// a handler (on_message) the listener itself takes, decodes and hands over every sample.
// Copies (icom's envelope; Cyclone serialises the ROS 2 image): a published slot of 16 KiB or
// more that fills a quarter of it is the serialised sample itself (icom's own serdata,
// dds/envelope_serdata.hpp: no copy before the socket); other
// loans, copying publish() and bridged slots are serialised once into a recycled block. The
// reader takes the received CDR bytes (dds_takecdr: no Cyclone deserialisation; received into
// a recycled block) and decodes them, validated; a frame of 64 KiB or more, received by the
// topic's only icom reader in the process, becomes its slot (SlotPool::adopt), the rest is
// copied into the endpoint's slot.
// Routing (PUSH-PULL, REQ-REP): see DdsRouter (dds/router.hpp) and docs/icom.md.

#include <dds/dds.h>

#include <atomic>
#include <cstdint>
#include <functional>
#include <memory>
#include <mutex>
#include <string>
#include <string_view>
#include <vector>

#include "dds/decode.hpp"
#include "dds/envelope_serdata.hpp"
#include "dds/participant.hpp"
#include "dds/router.hpp"
#include "dds/slot_pool.hpp"
#include "dds/wire_format.hpp"
#include "endpoint_counters.hpp"
#include "icom/internal/topic_transport.hpp"

namespace icom::internal {

class DdsTransport final : public TopicTransport {
 public:
  // @throws Error when an entity cannot be created or the options do not fit DDS.
  static std::shared_ptr<DdsTransport> open(std::shared_ptr<DdsParticipant> participant,
                                            const TopicOptions& options, Pattern pattern, Role role,
                                            const TopicSpec& spec);
  DdsTransport(std::shared_ptr<DdsParticipant> participant, const TopicOptions& options, Pattern pattern,
               Role role, const TopicSpec& spec);
  ~DdsTransport() override;

  const TopicOptions& options() const noexcept override { return options_; }
  Result<SlotView> loan(Lane lane, std::size_t size) noexcept override;
  Result<void> publish(SlotView& slot) noexcept override;
  void discard(SlotView& slot) noexcept override;
  Result<SlotView> receive(Lane lane, std::uint64_t correlation,
                           Clock::time_point deadline) noexcept override;
  void release(SlotView& slot) noexcept override;
  void refuse(SlotView& slot, std::string_view why) noexcept override;
  void withdraw(std::uint64_t correlation) noexcept override;
  // on_message(): the DATA_AVAILABLE listener takes, decodes and hands over every sample
  // itself, in Cyclone's thread; receive() then returns Errc::closed.
  bool set_handler(std::function<void(const SlotView&)> handler) override;
  // The copying publish() of writers: the wire format writes the caller's header and bytes
  // from where they are (the envelope points at them and dds_write serialises them from
  // there), as from a slot: no slot, no copy into one (that copy was one full pass over the
  // payload per message more than a loaned publish).
  Result<void> publish_copy(Lane lane, const FrameHeader* header, const void* data,
                            std::size_t size) noexcept override;
  void close() noexcept override;
  bool closed() const noexcept override { return closed_.load(std::memory_order_acquire); }
  EndpointStatistics statistics() const noexcept override;
  // Writers: the eligible readers of a routed writer (DdsRouter), else the matched readers.
  std::size_t readers() noexcept override;

  // Bridging (TopicOptions::bridge_dds): writes the message in `slot`, a slot of another
  // transport that stays the caller's, exactly as publish() would write one of ours but never
  // from the slot's memory: the envelope points at the slot's bytes and dds_write serialises
  // them from there (Cyclone's one copy). PUB-SUB writers only. Without a matched reader a volatile topic
  // skips the write (nobody would get it), so a bridge costs nothing until a remote subscriber appears.
  Result<void> write_from(const SlotView& slot) noexcept;

  // This endpoint's id on the wire (PUSH-PULL / REQ-REP routing), for tests.
  std::uint64_t id() const noexcept { return id_; }

 private:
  void create_entities(Role role);
  dds_entity_t make_writer(const std::string& topic, std::uint32_t lane);
  dds_entity_t make_reader(const std::string& topic, std::uint32_t lane, std::string_view kind);
  dds_qos_t* make_qos(std::uint32_t lane, bool reader) const;
  // Waits until `ready()` or the deadline (polling every ms); false on timeout or close.
  template <class Ready>
  bool wait_for(Ready&& ready, Clock::time_point deadline) noexcept;
  // publish() after the slot checks: the frame checks of `message`, then stamps `slot`
  // (sequence, time, REQ-REP correlation), routes and writes.
  // `own`: the slot is one of this transport's (publish()), so a large message may go out from
  // the slot's own memory (SlotPool::take_block, WireFormat::writes_from_slot); otherwise it is copied.
  Result<void> send(SlotView& slot, bool own) noexcept;
  Result<void> send(SlotView& slot, const dds::Outgoing& message, bool own = false) noexcept;
  // What take_one() did: nothing there, Cyclone refused, or one sample taken that was
  // skipped (not ours, a stale reply, refused by the decoder: counted, logged) or is in `out`
  // (a slot, or Errc::would_block when every slot is held: counted, the sample is lost).
  enum class Take { none, failed, skipped, done };
  Take take_one(std::uint32_t lane, std::uint64_t correlation, Result<SlotView>& out) noexcept;
  // The part of take_one() after the take: decodes (and unrefs) one taken sample.
  Take consume(ddsi_serdata* data, const dds_sample_info_t& info, std::uint32_t lane,
               std::uint64_t correlation, Result<SlotView>& out) noexcept;
  // Hands every sample there is to handler_ (under handler_mutex_).
  void deliver_all() noexcept;
  // Decodes one received sample (format_) into a slot; an error says why it was refused. `source`: the
  // taken serdata when it is one of ours (dds/envelope_serdata.hpp), whose block a large message's
  // slot may adopt instead of copying it.
  dds::DecodeError decode_into(std::span<const std::byte> cdr, std::uint32_t lane, std::uint64_t correlation,
                               dds_instance_handle_t writer, Result<SlotView>& out,
                               ddsi_serdata* source = nullptr) noexcept;
  // Only the endpoint's one thread counts (endpoints are not thread-safe): a load and a store,
  // not a locked read-modify-write, five of which sat on every message's path.
  void count(std::atomic<std::uint64_t>& counter, std::uint64_t amount = 1) noexcept {
    EndpointCounters::add(counter, amount);
  }

  std::shared_ptr<DdsParticipant> participant_;
  TopicOptions options_;
  Pattern pattern_;
  Role role_;
  TopicSpec spec_;
  std::uint64_t id_;
  std::uint64_t type_id_[2] = {0, 0};
  dds::Expectation expect_[2];
  std::unique_ptr<dds::WireFormat> format_;  // what the samples are on the wire, chosen once
  std::string dds_topic_[2];
  dds_entity_t writer_ = 0;                   // the lane we write
  const ddsi_sertype* write_type_ = nullptr;  // the writer's topic's sertype (nullptr: Cyclone's)
  dds_entity_t reader_ = 0;                   // the lane we read
  std::shared_ptr<std::atomic<std::uint32_t>> readers_on_topic_;  // icom readers of reader_'s topic here
  // Samples of reader_'s topic that Cyclone could not deserialise (counted from its log, see
  // dds/undecodable.hpp); those since undecodable_base_ are in our `dropped`.
  std::shared_ptr<std::atomic<std::uint64_t>> undecodable_;
  std::uint64_t undecodable_base_ = 0;
  std::uint32_t write_lane_ = 0;
  std::uint32_t read_lane_ = 0;
  // Arrivals: bumped by the reader's DATA_AVAILABLE listener in Cyclone's receive thread, and
  // by close(); receive() spins on it and sleeps on it (futex), see receive().
  std::atomic<std::uint32_t> arrivals_{0};
  std::atomic<std::uint32_t> sleepers_{0};
  static void on_data_available(dds_entity_t reader, void* self) noexcept;
  std::mutex handler_mutex_;  // one delivery at a time: the listener's, or set_handler()'s first
  std::function<void(const SlotView&)> handler_;
  std::atomic<bool> handled_{false};
  DdsRouter router_;
  bool routed_ = false;  // the writer addresses one reader per message
  std::uint64_t next_seq_ = 0;
  std::uint64_t next_correlation_ = 0;
  std::vector<std::pair<dds_instance_handle_t, std::uint64_t>> last_seq_;  // per writer, for `skipped`

  dds::SlotPool pool_;

  std::atomic<bool> closed_{false};
  EndpointCounters counters_;
};

}  // namespace icom::internal
