#include "dds/router.hpp"

#include <algorithm>
#include <cstdio>

namespace icom::internal {

void DdsRouter::refresh() noexcept {
  dds_publication_matched_status_t status{};
  if (dds_get_publication_matched_status(writer_, &status) < 0) return;
  if (status.total_count == total_ && status.current_count == peers_.size()) return;
  total_ = status.total_count;
  try {
    handles_.resize(std::max<std::size_t>(status.current_count + 16, handles_.size()));
    const dds_return_t n = dds_get_matched_subscriptions(writer_, handles_.data(), handles_.size());
    if (n < 0) return;
    std::vector<Peer> fresh;
    const auto now = Clock::now();
    for (dds_return_t i = 0; i < n; ++i) {
      const auto handle = handles_[static_cast<std::size_t>(i)];
      const auto known =
          std::find_if(peers_.begin(), peers_.end(), [&](const Peer& p) { return p.handle == handle; });
      if (known != peers_.end()) {
        fresh.push_back(*known);
        continue;
      }
      Peer peer{handle, 0, now};
      if (dds_builtintopic_endpoint_t* data = dds_get_matched_subscription_data(writer_, handle)) {
        void* value = nullptr;
        size_t size = 0;
        if (data->qos != nullptr && dds_qget_userdata(data->qos, &value, &size) && value != nullptr) {
          const std::string tag(static_cast<const char*>(value), size);
          unsigned long long id = 0, type = 0;
          char kind[16] = {};
          if (std::sscanf(tag.c_str(), "icom:%15[a-z]:%16llx:%16llx", kind, &id, &type) == 3 &&
              kind_ == kind && type == type_id_) {
            peer.id = id;
          }
          dds_free(value);
        }
        dds_builtintopic_free_endpoint(data);
      }
      fresh.push_back(peer);
    }
    peers_ = std::move(fresh);
    total_ = status.total_count;
  } catch (...) {
  }
}

std::uint64_t DdsRouter::pick() noexcept {
  refresh();
  const auto now = Clock::now();
  for (std::size_t tried = 0; tried < peers_.size(); ++tried) {
    const auto& peer = peers_[next_++ % peers_.size()];
    if (peer.id != 0 && now - peer.since >= grace_) return peer.id;
  }
  return 0;
}

bool DdsRouter::has(std::uint64_t id) noexcept {
  refresh();
  const auto now = Clock::now();
  return std::any_of(peers_.begin(), peers_.end(),
                     [&](const Peer& peer) { return peer.id == id && now - peer.since >= grace_; });
}

std::size_t DdsRouter::eligible() noexcept {
  refresh();
  const auto now = Clock::now();
  return static_cast<std::size_t>(std::count_if(peers_.begin(), peers_.end(), [&](const Peer& peer) {
    return peer.id != 0 && now - peer.since >= grace_;
  }));
}

}  // namespace icom::internal
