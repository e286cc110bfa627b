#include "icom/domain.hpp"

#include <algorithm>
#include <mutex>
#include <vector>

#include "dds/transport.hpp"
#include "icom/error.hpp"
#include "icom/shm_names.hpp"
#include "inproc/transport.hpp"
#include "shm/transport.hpp"

namespace icom {
namespace internal {
namespace {

// A PUB-SUB writer on inproc or shm that also writes every message to DDS (bridge_dds): loans,
// waits and statistics are the local transport's; publish hands the loaned slot's bytes to the
// DDS writer (serialised from the slot, the one copy DDS needs) and then publishes the slot
// locally. DDS first: once published locally the slot belongs to the topic, and with several
// writers it may be recycled while Cyclone still reads it.
class BridgedWriter final : public TopicTransport {
 public:
  BridgedWriter(std::shared_ptr<TopicTransport> local, std::shared_ptr<DdsTransport> dds) noexcept
      : local_(std::move(local)), dds_(std::move(dds)) {}

  const TopicOptions& options() const noexcept override { return local_->options(); }
  Result<SlotView> loan(Lane lane, std::size_t size) noexcept override { return local_->loan(lane, size); }
  // Both legs are attempted; the local leg's error comes first, then the DDS leg's.
  Result<void> publish(SlotView& slot) noexcept override {
    auto bridged = slot.data != nullptr ? dds_->write_from(slot) : Result<void>();
    auto local = local_->publish(slot);
    if (!local) return local;
    return bridged;
  }
  void discard(SlotView& slot) noexcept override { local_->discard(slot); }
  Result<SlotView> receive(Lane lane, std::uint64_t correlation,
                           Clock::time_point deadline) noexcept override {
    return local_->receive(lane, correlation, deadline);
  }
  void release(SlotView& slot) noexcept override { local_->release(slot); }
  void withdraw(std::uint64_t correlation) noexcept override { local_->withdraw(correlation); }
  void close() noexcept override {
    local_->close();
    dds_->close();
  }
  bool closed() const noexcept override { return local_->closed(); }
  EndpointStatistics statistics() const noexcept override { return local_->statistics(); }
  // The local leg's readers and the DDS leg's (a DDS subscriber of another process).
  std::size_t readers() noexcept override { return local_->readers() + dds_->readers(); }

 private:
  std::shared_ptr<TopicTransport> local_;
  std::shared_ptr<DdsTransport> dds_;
};

}  // namespace

static bool is_variable(const TopicSpec& spec) noexcept {
  for (const TypeOps* ops : spec.ops)
    if (ops != nullptr && !ops->fixed) return true;
  return false;
}

// What a Domain's endpoints share: kept alive by the Domain and by every endpoint.
class DomainState {
 public:
  DomainState(std::string system, Transport automatic, DdsSettings dds)
      : system_(std::move(system)), automatic_(automatic), dds_settings_(std::move(dds)) {}

  std::shared_ptr<TopicTransport> open(TopicOptions options, Pattern pattern, Role role,
                                       const TopicSpec& generic_spec) {
    options.pattern = pattern;
    if (options.transport == Transport::automatic) options.transport = automatic_;
    options.validate();
    TopicSpec spec = generic_spec;
    size_variable_lanes(spec, options.transport, options.max_payload);
    if (options.bridge_dds && options.transport == Transport::inproc && is_variable(spec)) {
      throw Error("topic '" + options.name + "': bridge_dds on inproc carries no serialised '" +
                  spec.identity + "' to bridge; use transport = shm (or dds)");
    }
    if (shut_down()) throw Error("topic '" + options.name + "': domain '" + system_ + "' is shut down");
    std::shared_ptr<TopicTransport> transport;
    switch (options.transport) {
      case Transport::inproc: transport = InprocTransport::open(inproc_, options, pattern, role, spec); break;
      case Transport::shm: transport = ShmTransport::open(system_, options, pattern, role, spec); break;
      case Transport::dds:
        transport = DdsTransport::open(dds_participant(), options, pattern, role, spec);
        break;
      case Transport::automatic: throw Error("topic '" + options.name + "': 'auto' cannot stand for itself");
    }
    if (options.bridge_dds && role == Role::writer && options.transport != Transport::dds) {
      // validate() refused bridge_dds on other patterns; the DDS leg is what a `dds` writer
      // of this topic would be (same options, so same DDS topic, type and QoS).
      TopicOptions dds_options = options;
      dds_options.transport = Transport::dds;
      dds_options.bridge_dds = false;
      transport = std::make_shared<BridgedWriter>(
          std::move(transport), DdsTransport::open(dds_participant(), dds_options, pattern, role, spec));
    }
    std::lock_guard lock(mutex_);
    std::erase_if(endpoints_,
                  [](const std::weak_ptr<TopicTransport>& endpoint) { return endpoint.expired(); });
    endpoints_.push_back(transport);
    if (shut_down_) transport->close();  // shutdown() ran while we were attaching
    return transport;
  }

  void shutdown() noexcept {
    std::vector<std::shared_ptr<TopicTransport>> open_endpoints;
    {
      std::lock_guard lock(mutex_);
      shut_down_ = true;
      for (auto& endpoint : endpoints_) {
        if (auto alive = endpoint.lock()) open_endpoints.push_back(std::move(alive));
      }
    }
    for (auto& endpoint : open_endpoints) endpoint->close();
  }

  bool shut_down() const noexcept {
    std::lock_guard lock(mutex_);
    return shut_down_;
  }
  const std::string& system() const noexcept { return system_; }
  Transport automatic() const noexcept { return automatic_; }
  const DdsSettings& dds_settings() const noexcept { return dds_settings_; }

 private:
  // The Cyclone participant of this domain, created with its first dds endpoint and kept
  // alive by the endpoints (not by the domain: a domain without dds endpoints holds none).
  std::shared_ptr<DdsParticipant> dds_participant() {
    std::lock_guard lock(dds_mutex_);
    if (auto alive = dds_.lock()) return alive;
    auto created = DdsParticipant::create(system_, dds_settings_);
    dds_ = created;
    return created;
  }

  const std::string system_;
  const Transport automatic_;
  const DdsSettings dds_settings_;
  InprocRegistry inproc_;
  std::mutex dds_mutex_;
  std::weak_ptr<DdsParticipant> dds_;
  mutable std::mutex mutex_;
  std::vector<std::weak_ptr<TopicTransport>> endpoints_;
  bool shut_down_ = false;
};

}  // namespace internal

Domain::Domain(std::string system, Transport automatic)
    : Domain(std::move(system), automatic, DdsSettings{}) {}

Domain::Domain(std::string system, Transport automatic, DdsSettings dds) {
  if (system.empty()) throw Error("icom domain: the system name is empty");
  if (automatic == Transport::automatic)
    throw Error("icom domain '" + system + "': 'auto' cannot stand for itself");
  dds.validate();
  state_ = std::make_shared<internal::DomainState>(std::move(system), automatic, std::move(dds));
}

Domain::~Domain() {
  shutdown();
}
Domain::Domain(Domain&&) noexcept = default;
Domain& Domain::operator=(Domain&& other) noexcept {
  if (this != &other) {
    shutdown();
    state_ = std::move(other.state_);
  }
  return *this;
}

const std::string& Domain::system() const noexcept {
  return state_->system();
}
Transport Domain::automatic_transport() const noexcept {
  return state_->automatic();
}
const DdsSettings& Domain::dds_settings() const noexcept {
  return state_->dds_settings();
}

void Domain::shutdown() noexcept {
  if (state_) state_->shutdown();
}

bool Domain::is_shut_down() const noexcept {
  return !state_ || state_->shut_down();
}

std::string Domain::segment_name(std::string_view topic) const {
  return shm_segment_path(state_->system(), topic);
}

std::shared_ptr<internal::TopicTransport> Domain::open(TopicOptions options, Pattern pattern,
                                                       internal::Role role, const internal::TopicSpec& spec) {
  if (!state_) throw Error("topic '" + options.name + "': the domain was moved from");
  return state_->open(std::move(options), pattern, role, spec);
}

}  // namespace icom
