#include "icom/domain.hpp"

#include <algorithm>
#include <mutex>
#include <vector>

#include "dds_transport.hpp"
#include "icom/error.hpp"
#include "inproc_transport.hpp"
#include "shm_transport.hpp"

namespace icom {
namespace internal {

// What a Domain's endpoints share: kept alive by the Domain and by every endpoint.
class DomainState {
 public:
  DomainState(std::string system, Transport automatic, DdsSettings dds)
      : system_(std::move(system)), automatic_(automatic), dds_settings_(std::move(dds)) {}

  std::shared_ptr<TopicTransport> open(TopicOptions options, Pattern pattern, Role role, const TopicSpec& spec) {
    options.pattern = pattern;
    if (options.transport == Transport::automatic) options.transport = automatic_;
    options.validate();
    if (shut_down()) throw Error("topic '" + options.name + "': domain '" + system_ + "' is shut down");
    std::shared_ptr<TopicTransport> transport;
    switch (options.transport) {
      case Transport::inproc:
        transport = InprocTransport::open(inproc_, options, pattern, role, spec);
        break;
      case Transport::shm:
        transport = ShmTransport::open(system_, options, pattern, role, spec);
        break;
      case Transport::dds:
        transport = DdsTransport::open(dds_participant(), options, pattern, role, spec);
        break;
      case Transport::automatic:
        throw Error("topic '" + options.name + "': 'auto' cannot stand for itself");
    }
    std::lock_guard lock(mutex_);
    std::erase_if(endpoints_, [](const std::weak_ptr<TopicTransport>& endpoint) { return endpoint.expired(); });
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

Domain::Domain(std::string system, Transport automatic) : Domain(std::move(system), automatic, DdsSettings{}) {}

Domain::Domain(std::string system, Transport automatic, DdsSettings dds) {
  if (system.empty()) throw Error("icom domain: the system name is empty");
  if (automatic == Transport::automatic) throw Error("icom domain '" + system + "': 'auto' cannot stand for itself");
  dds.validate();
  state_ = std::make_shared<internal::DomainState>(std::move(system), automatic, std::move(dds));
}

Domain::~Domain() { shutdown(); }
Domain::Domain(Domain&&) noexcept = default;
Domain& Domain::operator=(Domain&& other) noexcept {
  if (this != &other) {
    shutdown();
    state_ = std::move(other.state_);
  }
  return *this;
}

const std::string& Domain::system() const noexcept { return state_->system(); }
Transport Domain::automatic_transport() const noexcept { return state_->automatic(); }
const DdsSettings& Domain::dds_settings() const noexcept { return state_->dds_settings(); }

void Domain::shutdown() noexcept {
  if (state_) state_->shutdown();
}

bool Domain::is_shut_down() const noexcept { return !state_ || state_->shut_down(); }

std::string Domain::segment_name(std::string_view topic) const {
  return internal::ShmTransport::segment_name(state_->system(), topic);
}

std::shared_ptr<internal::TopicTransport> Domain::open(TopicOptions options, Pattern pattern, internal::Role role,
                                                       const internal::TopicSpec& spec) {
  if (!state_) throw Error("topic '" + options.name + "': the domain was moved from");
  return state_->open(std::move(options), pattern, role, spec);
}

}  // namespace icom
