// Built with -DCOMPAGE_ABI_VERSION=999: the loader must refuse it, naming both versions.
#include "compage/component.hpp"

namespace {
class FromTheFuture : public compage::Component {
 public:
  using Component::Component;
  void run() override {}
};
}  // namespace

COMPAGE_COMPONENT(test_abi_mismatch, FromTheFuture, "built against another ABI version")
