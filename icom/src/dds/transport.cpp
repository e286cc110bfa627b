#include "dds/transport.hpp"

#include <dds/ddsi/ddsi_serdata.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstring>
#include <random>
#include <thread>

#include "channel/wait.hpp"
#include "dds/undecodable.hpp"
#include "icom/error.hpp"
#include "icom/frame.hpp"
#include "icom/internal/type_ops.hpp"
#include "publish_clock.hpp"

namespace icom::internal {

namespace {

std::string sanitise_topic(std::string_view name) {
  std::string out;
  bool changed = false;
  for (const char c : name) {
    const bool plain =
        (c >= 'a' && c <= 'z') || (c >= 'A' && c <= 'Z') || (c >= '0' && c <= '9') || c == '_' || c == '/';
    out += plain ? c : '_';
    changed = changed || !plain;
  }
  if (changed) {
    char hash[20];
    std::snprintf(hash, sizeof hash, "_%08x", static_cast<unsigned>(dds::type_id(name, 0, 0, false, 0)));
    out += hash;
  }
  return out;
}

std::uint64_t random_id() {
  static std::mutex mutex;
  static std::mt19937_64 engine{std::random_device{}() ^ (static_cast<std::uint64_t>(::getpid()) << 32) ^
                                static_cast<std::uint64_t>(Clock::now().time_since_epoch().count())};
  std::lock_guard lock(mutex);
  std::uint64_t id = 0;
  while (id == 0) id = engine();
  return id;
}

// user_data of icom readers: "icom:<kind>:<id>:<type id>" (hex), read by the writers' routers.
std::string reader_tag(std::string_view kind, std::uint64_t id, std::uint64_t type) {
  char text[96];
  std::snprintf(text, sizeof text, "icom:%.*s:%016llx:%016llx", static_cast<int>(kind.size()), kind.data(),
                static_cast<unsigned long long>(id), static_cast<unsigned long long>(type));
  return text;
}

dds_duration_t to_dds(std::chrono::nanoseconds duration) {
  if (duration.count() >= DDS_INFINITY) return DDS_INFINITY;
  return static_cast<dds_duration_t>(duration.count());
}

// The writer of a received sample, for the log: its GUID as Cyclone's tracing prints it.
std::string writer_name(dds_entity_t reader, dds_instance_handle_t handle) {
  std::string name = "writer ";
  dds_builtintopic_endpoint_t* data = dds_get_matched_publication_data(reader, handle);
  if (data == nullptr) {  // unmatched meanwhile
    char text[32];
    std::snprintf(text, sizeof text, "(instance %llx)", static_cast<unsigned long long>(handle));
    return name + text;
  }
  for (std::size_t i = 0; i < sizeof data->key.v; ++i) {
    char text[4];
    std::snprintf(text, sizeof text, "%02x%s", data->key.v[i], i % 4 == 3 && i != 15 ? ":" : "");
    name += text;
  }
  dds_builtintopic_free_endpoint(data);
  return name;
}

constexpr std::size_t kHeader = sizeof(FrameHeader);
// spin_then_block: how long receive() spins (yielding) before it sleeps; as on shm.
constexpr auto kSpinBudget = std::chrono::microseconds(50);

}  // namespace

// ---- transport --------------------------------------------------------------------------------------

std::shared_ptr<DdsTransport> DdsTransport::open(std::shared_ptr<DdsParticipant> participant,
                                                 const TopicOptions& options, Pattern pattern, Role role,
                                                 const TopicSpec& spec) {
  return std::make_shared<DdsTransport>(std::move(participant), options, pattern, role, spec);
}

DdsTransport::DdsTransport(std::shared_ptr<DdsParticipant> participant, const TopicOptions& options,
                           Pattern pattern, Role role, const TopicSpec& spec)
    : participant_(std::move(participant)),
      options_(options),
      pattern_(pattern),
      role_(role),
      spec_(spec),
      id_(random_id()),
      pool_(participant_->recycler(), options_.name, options.depth + options.max_held) {
  for (std::uint32_t lane = 0; lane < 2; ++lane) {
    const std::string identity = spec.identity + (lane == 0 ? "" : " (reply)");
    type_id_[lane] = dds::type_id(identity, spec.message_size[0], spec.message_size[1], spec.frame,
                                  static_cast<int>(pattern));
    const TypeOps* ops = spec.ops[lane];
    expect_[lane] =
        dds::Expectation{type_id_[lane],      spec.frame && lane == 0,       spec.message_size[lane],
                         options.max_payload, ops != nullptr && !ops->fixed, ops};
  }
  format_ = dds::WireFormat::of(dds::EndpointContext{*participant_, options_, expect_}, spec);
  const std::string base = std::string(format_->topic_prefix()) + sanitise_topic(options.name);
  if (pattern == Pattern::req_rep) {
    dds_topic_[0] = base + "/request";
    dds_topic_[1] = base + "/reply";
  } else {
    dds_topic_[0] = base;
  }
  try {
    create_entities(role);
  } catch (...) {
    if (reader_ > 0) dds_delete(reader_);
    if (writer_ > 0) dds_delete(writer_);
    throw;
  }
}

DdsTransport::~DdsTransport() {
  if (reader_ > 0) dds_delete(reader_);  // waits for a listener call in progress
  if (readers_on_topic_) readers_on_topic_->fetch_sub(1, std::memory_order_acq_rel);
  if (writer_ > 0) dds_delete(writer_);
}

dds_qos_t* DdsTransport::make_qos(std::uint32_t lane, bool reader) const {
  dds_qos_t* qos = dds_create_qos();
  const bool request_reply = pattern_ == Pattern::req_rep;
  dds_qset_reliability(
      qos,
      options_.reliability == Reliability::reliable ? DDS_RELIABILITY_RELIABLE : DDS_RELIABILITY_BEST_EFFORT,
      to_dds(options_.block_timeout));
  // keep_latest: the last `depth`; block (and REQ-REP): everything, the writer waits for room.
  if (options_.policy == Policy::block || request_reply)
    dds_qset_history(qos, DDS_HISTORY_KEEP_ALL, 0);
  else
    dds_qset_history(qos, DDS_HISTORY_KEEP_LAST, static_cast<int32_t>(options_.depth));
  if (options_.policy == Policy::block && !request_reply && !reader) {
    // Bound the writer's unacknowledged queue to `depth` so that it waits like shm's block.
    dds_qset_resource_limits(qos, static_cast<int32_t>(std::max<std::uint32_t>(options_.depth, 1)),
                             DDS_LENGTH_UNLIMITED, DDS_LENGTH_UNLIMITED);
  }
  dds_qset_durability(qos, options_.durability == Durability::transient_local && lane == 0 && !request_reply
                               ? DDS_DURABILITY_TRANSIENT_LOCAL
                               : DDS_DURABILITY_VOLATILE);
  if (options_.durability == Durability::transient_local && lane == 0 && !request_reply) {
    // What late joiners get: the last `depth` messages (Cyclone's default keeps 1).
    dds_qset_durability_service(qos, 0, DDS_HISTORY_KEEP_LAST, static_cast<int32_t>(options_.depth),
                                DDS_LENGTH_UNLIMITED, DDS_LENGTH_UNLIMITED, DDS_LENGTH_UNLIMITED);
  }
  if (options_.deadline.count() > 0 && lane == 0 && !request_reply)
    dds_qset_deadline(qos, to_dds(options_.deadline));
  format_->set_qos(qos);
  return qos;
}

dds_entity_t DdsTransport::make_writer(const std::string& topic, std::uint32_t lane) {
  const auto made = participant_->topic(topic, *format_);
  const dds_entity_t topic_handle = made.handle;
  dds_qos_t* qos = make_qos(lane, false);
  const dds_entity_t writer = dds_create_writer(participant_->handle(), topic_handle, qos, nullptr);
  dds_delete_qos(qos);
  if (writer < 0)
    throw Error("topic '" + options_.name + "': cannot create a DDS writer on '" + topic + "' (" +
                dds_strretcode(writer) + ")");
  writer_ = writer;
  write_type_ = made.sertype;
  write_lane_ = lane;
  return writer;
}

dds_entity_t DdsTransport::make_reader(const std::string& topic, std::uint32_t lane, std::string_view kind) {
  const dds_entity_t topic_handle = participant_->topic(topic, *format_).handle;
  dds_qos_t* qos = make_qos(lane, true);
  const std::string tag = reader_tag(kind, id_, type_id_[lane]);
  dds_qset_userdata(qos, tag.data(), tag.size());
  // A listener, not a waitset: with a waitset on a read condition, perf showed the reader
  // thread woken by Cyclone's pthread_cond_broadcast going straight into a contended lock
  // (lll_lock_wait) that the receive thread still held, i.e. more context switches per
  // sample; the listener bumps our own word after Cyclone stored the sample.
  dds_listener_t* listener = dds_create_listener(this);
  dds_lset_data_available(listener, &DdsTransport::on_data_available);
  const dds_entity_t reader = dds_create_reader(participant_->handle(), topic_handle, qos, listener);
  dds_delete_listener(listener);
  dds_delete_qos(qos);
  if (reader < 0)
    throw Error("topic '" + options_.name + "': cannot create a DDS reader on '" + topic + "' (" +
                dds_strretcode(reader) + ")");
  reader_ = reader;
  read_lane_ = lane;
  readers_on_topic_ = participant_->readers(topic);
  readers_on_topic_->fetch_add(1, std::memory_order_acq_rel);
  undecodable_ = Undecodable::instance().counter(participant_->domain_id(), topic);
  undecodable_base_ = undecodable_->load(std::memory_order_relaxed);
  return reader;
}

void DdsTransport::on_data_available(dds_entity_t, void* self) noexcept {
  auto* transport = static_cast<DdsTransport*>(self);
  if (transport->handled_.load(std::memory_order_acquire)) {
    std::lock_guard lock(transport->handler_mutex_);
    transport->deliver_all();
    return;
  }
  bump_and_wake(transport->arrivals_, transport->sleepers_, FutexScope::process);
}

bool DdsTransport::set_handler(std::function<void(const SlotView&)> handler) {
  if (reader_ == 0) throw Error("topic '" + options_.name + "': on_message() is for readers");
  // A second call is refused before the lock: a listener delivering under it may be waiting for
  // a lock of the caller's (the handler's own), which the caller may hold right now.
  if (handled_.load(std::memory_order_acquire))
    throw Error("topic '" + options_.name + "': on_message() was called already (one handler per endpoint)");
  std::lock_guard lock(handler_mutex_);
  if (handled_.load(std::memory_order_relaxed))
    throw Error("topic '" + options_.name + "': on_message() was called already (one handler per endpoint)");
  handler_ = std::move(handler);
  // A listener call that saw handled_ false has left its sample in the reader's cache and
  // one that sees it true waits for this lock: the drain below loses nothing.
  handled_.store(true, std::memory_order_release);
  deliver_all();
  bump_and_wake(arrivals_, sleepers_, FutexScope::process);  // a receive() blocked meanwhile returns closed
  return true;
}

void DdsTransport::deliver_all() noexcept {
  // Up to kBatch samples per take, and no take that finds nothing after a short one: a
  // sample stored after the take gets a listener call of its own (Cyclone calls it after
  // storing, once the call in progress has returned), so a take that returned fewer than it
  // asked for has emptied the cache. (Taking one at a time until a take came back empty cost
  // an empty dds_takecdr, a reader lock and unlock, per message.)
  constexpr std::uint32_t kBatch = 16;
  ddsi_serdata* batch[kBatch];
  dds_sample_info_t infos[kBatch];
  for (;;) {
    if (closed()) return;
    const dds_return_t taken = dds_takecdr(reader_, batch, kBatch, infos, DDS_ANY_STATE);
    if (taken <= 0) return;
    const auto count_taken = static_cast<std::uint32_t>(taken);
    for (std::uint32_t i = 0; i < count_taken; ++i) {
      if (closed()) {  // what is left is dropped with the endpoint
        for (; i < count_taken; ++i) ddsi_serdata_unref(batch[i]);
        return;
      }
      Result<SlotView> out(Errc::closed);
      if (consume(batch[i], infos[i], read_lane_, 0, out) != Take::done || !out) continue;
      try {
        handler_(*out);  // the handler owns the slot (ReaderEndpoint's Sample releases it)
      } catch (const std::exception& error) {
        count(counters_.dropped);
        participant_->log("topic '" + options_.name + "': on_message() handler threw: " + error.what());
      } catch (...) {
        count(counters_.dropped);
        participant_->log("topic '" + options_.name + "': on_message() handler threw");
      }
    }
    if (count_taken < kBatch) return;
  }
}

void DdsTransport::create_entities(Role role) {
  const auto grace = std::chrono::duration_cast<Clock::duration>(participant_->settings().match_grace);
  switch (role) {
    case Role::writer:
      make_writer(dds_topic_[0], 0);
      if (pattern_ == Pattern::push_pull) {
        router_ = DdsRouter(writer_, "pull", type_id_[0], grace);
        routed_ = true;
      }
      break;
    case Role::subscriber: make_reader(dds_topic_[0], 0, "sub"); break;
    case Role::puller: make_reader(dds_topic_[0], 0, "pull"); break;
    case Role::requester:
      make_reader(dds_topic_[1], 1, "req");  // replies first: matched before a request goes out
      make_writer(dds_topic_[0], 0);
      router_ = DdsRouter(writer_, "rep", type_id_[0], grace);
      routed_ = true;
      break;
    case Role::replier:
      make_reader(dds_topic_[0], 0, "rep");
      make_writer(dds_topic_[1], 1);
      router_ = DdsRouter(writer_, "req", type_id_[1], grace);
      routed_ = true;
      break;
  }
}

Result<SlotView> DdsTransport::loan(Lane lane, std::size_t size) noexcept {
  if (closed()) return Result<SlotView>(Errc::stopped, options_.name);
  const auto index = static_cast<std::uint32_t>(lane);
  if (writer_ == 0 || index != write_lane_) return Result<SlotView>(Errc::closed, options_.name);
  const std::size_t capacity =
      expect_[index].frame ? kHeader + options_.max_payload : spec_.message_size[index];
  if (size > capacity) return Result<SlotView>(Errc::too_large, options_.name);
  // A variable type's loan is made for its serialised size, known by then (typed_slots.hpp).
  auto slot = pool_.grab(index, size, expect_[index].variable ? size : capacity);
  if (!slot && slot.error() == Errc::would_block) count(counters_.would_block);
  return slot;
}

void DdsTransport::discard(SlotView& slot) noexcept {
  pool_.give_back(slot);
  slot = SlotView{};
}

void DdsTransport::release(SlotView& slot) noexcept {
  pool_.give_back(slot);
  slot = SlotView{};
}

void DdsTransport::refuse(SlotView& slot, std::string_view why) noexcept {
  // Checked on receipt already (the format's decode): only a defect gets here.
  count(counters_.dropped);
  try {
    participant_->log("topic '" + options_.name + "': refused a received message: " + std::string(why));
  } catch (...) {
  }
  release(slot);
}

template <class Ready>
bool DdsTransport::wait_for(Ready&& ready, Clock::time_point deadline) noexcept {
  for (;;) {
    if (ready()) return true;
    if (closed() || Clock::now() >= deadline) return false;
    std::this_thread::sleep_for(std::chrono::milliseconds(1));
  }
}

Result<void> DdsTransport::publish(SlotView& slot) noexcept {
  struct Discard {
    DdsTransport* self;
    SlotView* slot;
    ~Discard() {  // the slot's buffer goes back; its stamps (correlation) stay for the caller
      self->pool_.give_back(*slot);
      slot->data = nullptr;
    }
  } discard_at_end{this, &slot};
  if (closed()) return Result<void>(Errc::stopped, options_.name);
  return send(slot, true);
}

Result<void> DdsTransport::publish_copy(Lane lane, const FrameHeader* header, const void* data,
                                        std::size_t size) noexcept {
  // The checks loan() and publish() make, in their order; no slot is taken (so no
  // would_block: nothing here holds a buffer).
  if (closed()) return Result<void>(Errc::stopped, options_.name);
  const auto index = static_cast<std::uint32_t>(lane);
  if (writer_ == 0 || index != write_lane_) return Result<void>(Errc::closed, options_.name);
  const bool frame = expect_[index].frame;
  if (frame != (header != nullptr)) return Result<void>(Errc::type_mismatch, options_.name);
  if (size > (frame ? options_.max_payload : spec_.message_size[index]))
    return Result<void>(Errc::too_large, options_.name);
  SlotView slot;  // the stamps only: the bytes stay the caller's
  slot.lane = index;
  slot.size = size;
  // An empty payload may come without memory (an empty span); Cyclone gets a valid pointer.
  static constexpr std::byte kNothing{};
  const auto* bytes = data != nullptr ? static_cast<const std::byte*>(data) : &kNothing;
  if (!frame) return send(slot, dds::Outgoing{nullptr, bytes, size});
  FrameHeader stamped = *header;
  stamped.payload_size = size;
  return send(slot, dds::Outgoing{&stamped, bytes, size});
}

Result<void> DdsTransport::write_from(const SlotView& slot) noexcept {
  if (closed()) return Result<void>(Errc::stopped, options_.name);
  if (role_ != Role::writer || pattern_ != Pattern::pub_sub) return Result<void>(Errc::closed, options_.name);
  if (options_.durability == Durability::volatile_) {
    dds_publication_matched_status_t matched{};
    if (dds_get_publication_matched_status(writer_, &matched) == 0 && matched.current_count == 0) return {};
  }
  SlotView copy = slot;  // the stamps are ours (per-writer DDS sequence); the bytes stay where they are
  copy.correlation = 0;
  copy.origin = 0;
  return send(copy, false);
}

Result<void> DdsTransport::send(SlotView& slot, bool own) noexcept {
  if (slot.data == nullptr || writer_ == 0) return Result<void>(Errc::closed, options_.name);
  dds::Outgoing message;
  if (expect_[write_lane_].frame) {
    const auto* header = reinterpret_cast<const FrameHeader*>(slot.data);
    if (header->payload_size > slot.capacity - kHeader) return Result<void>(Errc::too_large, options_.name);
    message = {header, slot.data + kHeader, static_cast<std::size_t>(header->payload_size)};
  } else {
    message = {nullptr, slot.data, slot.size};
  }
  return send(slot, message, own);
}

Result<void> DdsTransport::send(SlotView& slot, const dds::Outgoing& message, bool own) noexcept {
  if (writer_ == 0) return Result<void>(Errc::closed, options_.name);
  if (message.header != nullptr) {
    const auto& header = *message.header;
    if (header.payload_size != message.size || header.payload_size > options_.max_payload ||
        header.payload_size > UINT32_MAX) {
      return Result<void>(Errc::too_large, options_.name);
    }
    // What every receiver would refuse is refused here.
    if (dds::check_frame(header, static_cast<std::size_t>(header.payload_size), options_.max_payload) !=
        dds::DecodeError::ok) {
      return Result<void>(Errc::type_mismatch, options_.name);
    }
    slot.size = kHeader + message.size;
  }
  slot.sequence = ++next_seq_;
  slot.publish_time_ns = PublishClock::monotonic_ns();
  slot.dropped = 0;
  std::uint64_t target = 0;
  if (role_ == Role::requester) {
    const auto deadline = deadline_after(options_.block_timeout);
    slot.correlation = ++next_correlation_;
    slot.origin = id_;
    if (!wait_for([&] { return (target = router_.pick()) != 0; }, deadline)) {
      if (closed()) return Result<void>(Errc::stopped, options_.name);
      count(counters_.timeouts);
      return Result<void>(Errc::timeout, options_.name);
    }
  } else if (role_ == Role::replier) {
    target = slot.origin;
    // The requester's reply reader must be matched, else the reply would go nowhere.
    const auto until =
        std::min(deadline_after(options_.block_timeout), deadline_after(std::chrono::seconds(1)));
    if (!wait_for([&] { return router_.has(target); }, until)) {
      if (closed()) return Result<void>(Errc::stopped, options_.name);
      count(counters_.dropped);
      return {};
    }
  } else if (routed_) {
    const bool block = options_.policy == Policy::block;
    if (!wait_for([&] { return (target = router_.pick()) != 0; },
                  block ? deadline_after(options_.block_timeout) : Clock::time_point::min())) {
      if (closed()) return Result<void>(Errc::stopped, options_.name);
      if (block) {
        count(counters_.timeouts);
        return Result<void>(Errc::timeout, options_.name);
      }
      count(counters_.dropped);  // keep_latest with no puller: the item gives way at once
      slot.dropped = 1;
      return {};
    }
  }
  // Small messages are copied: a block per message would cost more than the copy. So is a
  // message that fills less than a quarter of its slot (a slot holds the topic's largest
  // message): its block would stay in Cyclone's history until acknowledged, mostly empty.
  constexpr std::size_t kFromSlot = 16 * 1024;
  const bool from_slot =
      own && message.size >= kFromSlot && message.size >= slot.capacity / 4 && format_->writes_from_slot();
  auto written = format_->write(dds::Writer{writer_, write_type_, write_lane_}, slot, message, target,
                                from_slot ? pool_.take_block(slot) : dds::Block{});
  if (!written) {
    if (written.error() == Errc::timeout) count(counters_.timeouts);
    return written;
  }
  count(counters_.messages);
  count(counters_.bytes, slot.size);
  return written;
}

std::size_t DdsTransport::readers() noexcept {
  if (writer_ == 0 || role_ != Role::writer || closed()) return 0;
  if (routed_) return router_.eligible();
  dds_publication_matched_status_t matched{};
  if (dds_get_publication_matched_status(writer_, &matched) < 0) return 0;
  return matched.current_count;
}

void DdsTransport::withdraw(std::uint64_t) noexcept {
  // A request on the wire cannot be taken back; its late reply is dropped by correlation.
}

dds::DecodeError DdsTransport::decode_into(std::span<const std::byte> cdr, std::uint32_t lane,
                                           std::uint64_t correlation, dds_instance_handle_t writer,
                                           Result<SlotView>& out, ddsi_serdata* source) noexcept {
  dds::Incoming in;
  if (const auto error = format_->decode(cdr, lane, in); error != dds::DecodeError::ok) return error;
  if (in.target != 0 && in.target != id_) {
    out = Result<SlotView>(Errc::closed);  // not ours: skip silently
    return dds::DecodeError::ok;
  }
  if (lane == 1 && in.correlation != correlation) {
    out = Result<SlotView>(Errc::closed);  // a late reply to a request we gave up on
    return dds::DecodeError::ok;
  }
  // A large message stays where Cyclone received it: the slot adopts the serdata's block.
  Result<SlotView> grabbed(Errc::closed);
  if (source != nullptr && in.in_place && in.data_size >= dds::Recycler::kMinKept &&
      readers_on_topic_->load(std::memory_order_acquire) == 1) {
    auto* message = const_cast<std::byte*>(in.data) - (in.frame ? kHeader : 0);
    grabbed = pool_.adopt(lane, source, message, in.size);
  }
  const bool adopted = grabbed && grabbed->data != nullptr;
  if (!adopted && (grabbed || grabbed.error() != Errc::would_block))
    grabbed = pool_.grab(lane, in.size, in.size);
  if (!grabbed) {
    out = grabbed;
    return dds::DecodeError::ok;
  }
  SlotView slot = *grabbed;
  format_->place(in, slot.data, adopted);
  slot.sequence = in.sequence;
  slot.publish_time_ns = in.publish_time_ns;
  slot.correlation = in.correlation;
  slot.origin = in.origin;
  // Messages this reader never saw from that writer (keep_latest: overwritten in its history).
  auto last = std::find_if(last_seq_.begin(), last_seq_.end(),
                           [&](const auto& item) { return item.first == writer; });
  if (last == last_seq_.end()) {
    try {
      last_seq_.emplace_back(writer, slot.sequence);
    } catch (...) {
    }
  } else {
    if (slot.sequence > last->second + 1) slot.skipped = slot.sequence - last->second - 1;
    last->second = slot.sequence;
  }
  out = slot;
  return dds::DecodeError::ok;
}

DdsTransport::Take DdsTransport::take_one(std::uint32_t index, std::uint64_t correlation,
                                          Result<SlotView>& out) noexcept {
  ddsi_serdata* data = nullptr;
  dds_sample_info_t info{};
  const dds_return_t taken = dds_takecdr(reader_, &data, 1, &info, DDS_ANY_STATE);
  if (taken < 0) return Take::failed;
  if (taken == 0) return Take::none;
  return consume(data, info, index, correlation, out);
}

DdsTransport::Take DdsTransport::consume(ddsi_serdata* data, const dds_sample_info_t& info,
                                         std::uint32_t index, std::uint64_t correlation,
                                         Result<SlotView>& out) noexcept {
  out = Result<SlotView>(Errc::closed);
  dds::DecodeError error = dds::DecodeError::ok;
  std::span<const std::byte> ours;
  if (info.valid_data && dds::serialised_bytes(data, ours)) {  // icom's serdata: one contiguous block
    error = decode_into(ours, index, correlation, info.publication_handle, out, data);
  } else if (info.valid_data) {
    const std::size_t size = ddsi_serdata_size(data);
    ddsrt_iovec_t iov{};
    ddsi_serdata* ref = ddsi_serdata_to_ser_ref(data, 0, size, &iov);
    if (iov.iov_len >= size) {
      error = decode_into({static_cast<const std::byte*>(iov.iov_base), size}, index, correlation,
                          info.publication_handle, out);
    } else {  // not contiguous (not so for Cyclone's default serdata): gather it
      ddsi_serdata_to_ser_unref(ref, &iov);
      ref = nullptr;
      try {
        std::vector<std::byte> scratch(size);
        ddsi_serdata_to_ser(data, 0, size, scratch.data());
        error = decode_into(scratch, index, correlation, info.publication_handle, out);
      } catch (...) {
        error = dds::DecodeError::truncated;
      }
    }
    if (ref != nullptr) ddsi_serdata_to_ser_unref(ref, &iov);
  }
  ddsi_serdata_unref(data);
  if (error != dds::DecodeError::ok) {
    count(counters_.dropped);
    // The message (with the writer's GUID, a look-up) is made only when it is printed.
    if (participant_->next_log()) {
      try {
        participant_->emit("topic '" + options_.name + "' (DDS '" + dds_topic_[index] +
                           "'): rejected a sample from " + writer_name(reader_, info.publication_handle) +
                           ": " + std::string(dds::to_string(error)) +
                           format_->refusal_detail());  // a typed body: the member and the byte
      } catch (...) {
      }
    }
    return Take::skipped;
  }
  if (out) {
    count(counters_.messages);
    count(counters_.bytes, out->size);
    count(counters_.skipped, out->skipped);
    // Latency from the writer's DDS source timestamp (CLOCK_REALTIME, set by its dds_write):
    // exact between the processes of one host, across hosts as good as their clocks agree; a
    // sample stamped "later" than now (a clock ahead of ours) is not recorded.
    if (options_.timestamps && info.source_timestamp > 0) {
      const dds_time_t now = dds_time();
      if (now >= info.source_timestamp) counters_.latency.record(now - info.source_timestamp);
    }
    return Take::done;
  }
  if (out.error() == Errc::would_block) {
    count(counters_.would_block);
    out = Result<SlotView>(Errc::would_block, options_.name);
    return Take::done;
  }
  return Take::skipped;  // another reader's or a stale reply
}

Result<SlotView> DdsTransport::receive(Lane lane, std::uint64_t correlation,
                                       Clock::time_point deadline) noexcept {
  const auto index = static_cast<std::uint32_t>(lane);
  if (closed()) return Result<SlotView>(Errc::stopped, options_.name);
  if (reader_ == 0 || index != read_lane_) return Result<SlotView>(Errc::closed, options_.name);
  for (;;) {
    if (closed()) return Result<SlotView>(Errc::stopped, options_.name);
    if (handled_.load(std::memory_order_acquire)) return Result<SlotView>(Errc::closed, options_.name);
    // Read before taking: a sample stored after the take bumps it, so the wait below returns.
    const std::uint32_t seen = arrivals_.load(std::memory_order_acquire);
    Result<SlotView> out(Errc::closed);
    const Take taken = take_one(index, correlation, out);
    if (taken == Take::failed) return Result<SlotView>(Errc::closed, options_.name);
    if (taken == Take::done) return out;
    if (taken == Take::skipped) continue;
    const auto now = Clock::now();
    if (now >= deadline) {
      count(counters_.timeouts);
      return Result<SlotView>(Errc::timeout, options_.name);
    }
    // spin_then_block / busy_poll spin on the word itself, not on dds_takecdr (whose reader
    // cache lock the receive thread needs to store the very sample we wait for), and yield
    // the CPU while spinning: the sample is delivered by Cyclone's receive thread, which may
    // need this very CPU (with pause-spinning on 2 CPUs the receive thread waited out the
    // whole spin budget: ~125 us round trips instead of ~30).
    if (options_.wait != WaitStrategy::block) {
      const auto spin_end =
          options_.wait == WaitStrategy::busy_poll ? deadline : std::min(deadline, now + kSpinBudget);
      bool changed = false;
      for (unsigned i = 1; !changed; ++i) {
        if (arrivals_.load(std::memory_order_acquire) != seen)
          changed = true;
        else if (closed())
          return Result<SlotView>(Errc::stopped, options_.name);
        else if ((i & 15u) == 0 && Clock::now() >= spin_end)
          break;
        else
          std::this_thread::yield();
      }
      if (changed) continue;
    }
    // Sleep until the listener bumps the word (or close() does, or the deadline). The word is
    // in this process's heap: private futexes (shared ones cost a page lookup per wait and
    // wake, half of it in Cyclone's receive thread, which wakes us). The loop re-checks closed,
    // takes again and re-reads the clock.
    if (wait_for_change(arrivals_, sleepers_, seen, deadline, Clock::time_point::max(), WaitStrategy::block,
                        closed_, FutexScope::process) == WaitOutcome::stopped) {
      return Result<SlotView>(Errc::stopped, options_.name);
    }
  }
}

void DdsTransport::close() noexcept {
  closed_.store(true, std::memory_order_release);
  bump_and_wake(arrivals_, sleepers_, FutexScope::process);
}

EndpointStatistics DdsTransport::statistics() const noexcept {
  EndpointStatistics snapshot = counters_.snapshot();
  if (undecodable_) snapshot.dropped += undecodable_->load(std::memory_order_relaxed) - undecodable_base_;
  return snapshot;
}

}  // namespace icom::internal
