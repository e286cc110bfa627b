#include "icom/result.hpp"

#include <cstdio>
#include <cstdlib>

namespace icom {

std::string_view to_string(Errc code) noexcept {
  switch (code) {
    case Errc::timeout: return "timed out";
    case Errc::stopped: return "stopped (endpoint closed or domain shut down)";
    case Errc::too_large: return "message larger than the topic's max_payload";
    case Errc::would_block: return "every slot is held by receivers (keep_latest never waits)";
    case Errc::type_mismatch: return "message type mismatch";
    case Errc::corrupt: return "shared state is corrupt";
    case Errc::closed: return "endpoint closed or peer gone";
  }
  return "unknown error";
}

std::string ErrorInfo::message() const {
  std::string text;
  if (!topic_.empty()) text = "topic '" + std::string(topic_) + "': ";
  text += to_string(code_);
  return text;
}

namespace internal {
void bad_result_access(const ErrorInfo& error) noexcept {
  std::fprintf(stderr, "icom: value() of a failed Result: %s\n", error.message().c_str());
  std::abort();
}
}  // namespace internal

}  // namespace icom
