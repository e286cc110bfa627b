// Calls a function that is defined nowhere: dlopen(RTLD_NOW) must fail, naming the symbol.
#include "compage/component.hpp"

extern "C" int compage_test_symbol_defined_nowhere(int);

namespace {
class Unresolved : public compage::Component {
 public:
  using Component::Component;
  void run() override { (void)compage_test_symbol_defined_nowhere(1); }
};
}  // namespace

COMPAGE_COMPONENT(test_undefined_symbol, Unresolved, "needs a symbol nobody defines")
