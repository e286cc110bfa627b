#include "dds/undecodable.hpp"

#include <cstdio>
#include <string_view>

namespace icom::internal {

Undecodable& Undecodable::instance() {
  static auto* made = new Undecodable;  // never destroyed: Cyclone may log until exit
  return *made;
}

void Undecodable::install() {
  std::call_once(installed_, [] { dds_set_log_sink(&Undecodable::sink, nullptr); });
}

std::shared_ptr<std::atomic<std::uint64_t>> Undecodable::counter(std::uint32_t domain,
                                                                 const std::string& topic) {
  std::lock_guard lock(mutex_);
  auto& count = counters_[{domain, topic}];
  if (!count) count = std::make_shared<std::atomic<std::uint64_t>>(0);
  return count;
}

void Undecodable::sink(void*, const dds_log_data_t* data) {
  (void)std::fwrite(data->message - data->hdrsize, 1, data->hdrsize + data->size + 1, stderr);
  (void)std::fflush(stderr);
  if ((data->priority & DDS_LC_WARNING) == 0) return;
  const std::string_view text(data->message, data->size);
  constexpr std::string_view kBefore = ": deserialization ", kAfter = " failed (";
  const auto begin = text.find(kBefore);
  const auto end = text.rfind(kAfter);
  if (text.find("data(application") == std::string_view::npos || begin == std::string_view::npos ||
      end == std::string_view::npos || end < begin + kBefore.size())
    return;
  const auto topic_and_type = text.substr(begin + kBefore.size(), end - begin - kBefore.size());
  const auto slash = topic_and_type.rfind('/');  // type names have no '/', topic names may
  if (slash == std::string_view::npos) return;
  // The domain id: Cyclone 0.10.2 leaves data->domid 0, its header says "<time> [<id>] <thread>:".
  const std::string_view header(data->message - data->hdrsize, data->hdrsize);
  const auto open = header.find('['), close = header.find(']');
  if (open == std::string_view::npos || close == std::string_view::npos || close <= open + 1) return;
  std::uint32_t domain = 0;
  for (const char c : header.substr(open + 1, close - open - 1)) {
    if (c < '0' || c > '9' || domain > 100000) return;
    domain = domain * 10 + static_cast<std::uint32_t>(c - '0');
  }
  try {
    instance().count(domain, std::string(topic_and_type.substr(0, slash)));
  } catch (...) {
  }
}

void Undecodable::count(std::uint32_t domain, const std::string& topic) {
  std::lock_guard lock(mutex_);
  const auto found = counters_.find({domain, topic});
  if (found != counters_.end()) found->second->fetch_add(1, std::memory_order_relaxed);
}

}  // namespace icom::internal
