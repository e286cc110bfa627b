#pragma once
// DdsTransport: TopicTransport over Eclipse Cyclone DDS (C API), by deep copy.
//
// Wire: every icom topic is one DDS topic `icom/<name>` (REQ-REP: `icom/<name>/request` and
// `icom/<name>/reply`) of type icom_dds::Envelope2 (a fixed block of little-endian fields,
// then the bytes: icom/idl/icom_dds.idl) in partition `icom.<system>`; a topic marked ros2 is
// `rt/<name>` of type sensor_msgs::msg::dds_::Image_ in the default partition.
// Waiting: a DATA_AVAILABLE listener bumps a word the reader thread spins or sleeps on (one
// futex wake, no lock shared with Cyclone's receive thread); see DdsTransport::receive. With
// a handler (on_message) the listener itself takes, decodes and hands over every sample.
// Copies: a published slot of 16 KiB or more that fills a quarter of it is the serialised
// sample itself (icom's own serdata, dds_serdata.hpp: no copy before the socket); other
// loans, copying publish() and bridged slots are serialised once into a recycled block. The
// reader takes the received CDR bytes (dds_takecdr: no Cyclone deserialisation; received into
// a recycled block) and decodes them, validated; a frame of 64 KiB or more, received by the
// topic's only icom reader in the process, becomes its slot (DdsTransport::adopt), the rest is
// copied into the endpoint's slot.
// Routing (PUSH-PULL, REQ-REP): see DdsRouter in dds_transport.cpp and docs/icom.md.

#include <dds/dds.h>

#include <atomic>
#include <cstdint>
#include <functional>
#include <memory>
#include <mutex>
#include <string>
#include <string_view>
#include <vector>

#include "dds_decode.hpp"
#include "dds_serdata.hpp"
#include "endpoint_counters.hpp"
#include "icom/internal/topic_transport.hpp"

namespace icom::internal {

class CycloneDomain;

// One Cyclone participant for one icom Domain; endpoints keep it alive.
class DdsParticipant {
 public:
  // @throws Error when Cyclone cannot start (bad configuration, no such interface).
  static std::shared_ptr<DdsParticipant> create(const std::string& system, const DdsSettings& settings);
  DdsParticipant(std::shared_ptr<CycloneDomain> domain, dds_entity_t participant, std::string system,
                 DdsSettings settings);
  ~DdsParticipant();
  DdsParticipant(const DdsParticipant&) = delete;
  DdsParticipant& operator=(const DdsParticipant&) = delete;

  dds_entity_t handle() const noexcept { return participant_; }
  const std::string& partition() const noexcept { return partition_; }
  const DdsSettings& settings() const noexcept { return settings_; }
  std::uint32_t domain_id() const noexcept;
  // The topic of this participant with that name and type (created once). The envelope's type
  // is icom's own sertype (dds_serdata.hpp); others are made from the descriptor.
  struct Topic {
    dds_entity_t handle = 0;
    const ddsi_sertype* sertype = nullptr;  // the envelope's sertype; nullptr for the others
  };
  Topic topic(const std::string& name, const dds_topic_descriptor_t* descriptor);
  // Blocks for slots and serialised samples (shared with the envelope sertype's serdatas).
  dds::Recycler& recycler() const noexcept { return *recycler_; }
  // The count of icom readers of that DDS topic in this process and domain (see decode_into).
  std::shared_ptr<std::atomic<std::uint32_t>> readers(const std::string& topic);
  // Logs an error about received data (rate-limited: the first 20, then every 1000th).
  void log(const std::string& message) noexcept;
  // The same in two steps, for a message that costs something to make: whether the next one
  // is printed (counts it), then printing it.
  bool next_log() noexcept;
  void emit(const std::string& message) noexcept;

 private:
  std::shared_ptr<CycloneDomain> domain_;
  dds_entity_t participant_;
  std::string partition_;
  DdsSettings settings_;
  dds::Recycler* recycler_;  // counted reference
  std::mutex mutex_;
  std::vector<std::pair<std::string, Topic>> topics_;
  std::atomic<std::uint64_t> logged_{0};
};

// The matched readers of one writer that may be given work: icom readers of the wanted kind
// and type, matched for at least `grace` (see docs/icom.md, PUSH-PULL over DDS).
class DdsRouter {
 public:
  DdsRouter() = default;
  DdsRouter(dds_entity_t writer, std::string kind, std::uint64_t type_id, Clock::duration grace)
      : writer_(writer), kind_(std::move(kind)), type_id_(type_id), grace_(grace) {}
  // The next eligible reader's id in round-robin order; 0 if none.
  std::uint64_t pick() noexcept;
  // Whether reader `id` is matched and eligible.
  bool has(std::uint64_t id) noexcept;
  // How many matched readers are eligible now.
  std::size_t eligible() noexcept;

 private:
  struct Peer {
    dds_instance_handle_t handle;
    std::uint64_t id;  // 0: not an icom reader of our kind and type
    Clock::time_point since;
  };
  void refresh() noexcept;
  dds_entity_t writer_ = 0;
  std::string kind_;
  std::uint64_t type_id_ = 0;
  Clock::duration grace_{};
  std::vector<Peer> peers_;
  std::vector<dds_instance_handle_t> handles_;
  std::uint32_t total_ = 0;
  std::size_t next_ = 0;
};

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
  void withdraw(std::uint64_t correlation) noexcept override;
  // on_message(): the DATA_AVAILABLE listener takes, decodes and hands over every sample
  // itself, in Cyclone's thread; receive() then returns Errc::closed.
  bool set_handler(std::function<void(const SlotView&)> handler) override;
  // The copying publish() of writers: the envelope points at the caller's header and bytes
  // and dds_write serialises them from there, as from a slot: no slot, no copy into one
  // (that copy was one full pass over the payload per message more than a loaned publish).
  Result<void> publish_copy(Lane lane, const FrameHeader* header, const void* data,
                            std::size_t size) noexcept override;
  void close() noexcept override;
  bool closed() const noexcept override { return closed_.load(std::memory_order_acquire); }
  EndpointStatistics statistics() const noexcept override;
  // Writers: the eligible readers of a routed writer (DdsRouter), else the matched readers.
  std::size_t readers() noexcept override;

  // Bridging (TopicOptions::bridge_dds): writes the message in `slot`, a slot of another
  // transport that stays the caller's, exactly as publish() would write one of ours: the
  // envelope points at the slot's bytes and dds_write serialises them from there (Cyclone's
  // one copy). PUB-SUB writers only. Without a matched reader a volatile topic skips the write
  // (nobody would get it), so a bridge costs nothing until a remote subscriber appears.
  Result<void> write_from(const SlotView& slot) noexcept;

  // This endpoint's id on the wire (PUSH-PULL / REQ-REP routing), for tests.
  std::uint64_t id() const noexcept { return id_; }

 private:
  // A slot's memory: a recycler block with room for the envelope's CDR prefix before the slot's
  // data and its padding after (dds::kSlotHeadroom, kSlotTailroom), so that publish() can hand
  // the block to Cyclone as the serialised sample (see dds_serdata.hpp). Such a block is
  // Cyclone's from then on; the slot gets another at its next loan.
  // A reader's slot may instead be the block a large sample was received into (adopt()):
  // `data` then points at the message inside it.
  struct Buffer {
    dds::Block block;
    std::byte* data = nullptr;  // the slot's first byte
    std::size_t capacity = 0;   // what a loan may use: block.capacity - headroom - tailroom
    bool busy = false;
  };
  void create_entities(Role role);
  dds_entity_t make_writer(const std::string& topic, std::uint32_t lane);
  dds_entity_t make_reader(const std::string& topic, std::uint32_t lane, std::string_view kind);
  dds_qos_t* make_qos(std::uint32_t lane, bool reader) const;
  Result<SlotView> grab(std::uint32_t lane, std::size_t size, std::size_t capacity) noexcept;
  void give_back(const SlotView& slot) noexcept;
  // Waits until `ready()` or the deadline (polling every ms); false on timeout or close.
  template <class Ready>
  bool wait_for(Ready&& ready, Clock::time_point deadline) noexcept;
  // What goes on the wire: for frames a header and its payload, for structs the bytes;
  // wherever they are (a slot of ours, a bridged slot, the caller's memory).
  struct Outgoing {
    const FrameHeader* header = nullptr;  // frames only
    const std::byte* data = nullptr;      // the payload (frames), the message (structs)
    std::size_t size = 0;                 // bytes at data
  };
  // publish() after the slot checks: the frame checks of `message`, then stamps `slot`
  // (sequence, time, REQ-REP correlation), routes and writes.
  // `own`: the slot is one of this transport's (publish()), so a large message goes out from
  // the slot's own memory (write_serialised); otherwise (bridging) it is copied.
  Result<void> send(SlotView& slot, bool own) noexcept;
  Result<void> send(SlotView& slot, const Outgoing& message, bool own = false) noexcept;
  Result<void> write_envelope(const SlotView& slot, const Outgoing& message, std::uint64_t target) noexcept;
  // The zero-copy write of a message in our slot `slot`: the CDR prefix goes just before the
  // payload, the slot's block becomes the serdata's (dds_writecdr).
  Result<void> write_serialised(const SlotView& slot, const Outgoing& message, std::uint64_t target) noexcept;
  static void encode_fields(const SlotView& slot, const Outgoing& message, std::uint64_t type_id,
                            std::uint64_t target, std::uint8_t* out) noexcept;
  Result<void> write_ros_image(const Outgoing& message) noexcept;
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
  // Decodes one received sample into a slot; an error says why it was refused. `source`: the
  // taken serdata when it is one of ours (dds_serdata.hpp), whose block a large message's
  // slot may adopt instead of copying it.
  dds::DecodeError decode_into(std::span<const std::byte> cdr, std::uint32_t lane, std::uint64_t correlation,
                               dds_instance_handle_t writer, Result<SlotView>& out,
                               ddsi_serdata* source = nullptr) noexcept;
  // A free slot whose memory becomes the block of `source` (the slot's old block goes to the
  // serdata, and to the recycler with it); `message` points into that block, `size` bytes of
  // slot (a frame's header, written just before the payload, included). A slot with
  // data == nullptr when `source` is not ours alone; Errc::would_block when every slot is held.
  Result<SlotView> adopt(std::uint32_t lane, ddsi_serdata* source, std::byte* message,
                         std::size_t size) noexcept;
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
  std::string dds_topic_[2];
  dds_entity_t writer_ = 0;  // the lane we write
  const ddsi_sertype* write_type_ = nullptr;  // the writer's envelope sertype (nullptr: ros2)
  dds_entity_t reader_ = 0;  // the lane we read
  std::shared_ptr<std::atomic<std::uint32_t>> readers_on_topic_;  // icom readers of reader_'s topic here
  // Samples of reader_'s topic that Cyclone could not deserialise (counted from its log, see
  // Undecodable in dds_transport.cpp); those since undecodable_base_ are in our `dropped`.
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

  std::mutex pool_mutex_;
  std::vector<Buffer> pool_;

  std::atomic<bool> closed_{false};
  EndpointCounters counters_;
};

}  // namespace icom::internal
