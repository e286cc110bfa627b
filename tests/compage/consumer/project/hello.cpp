// A component built against the installed compage package.
#include <compage/component.hpp>

class Hello : public compage::PeriodicComponent {
 public:
  static compage::Schema parameters() { return {compage::Parameter::string("greeting", "hello", "what to say")}; }
  explicit Hello(compage::Context& ctx) : PeriodicComponent(ctx), greeting_(param<std::string>("greeting")) {}
  ~Hello() override { log().info("said '{}' {} times", greeting_, ticks_); }
  void step() override { log().info("{} #{}", greeting_, ++ticks_); }

 private:
  std::string greeting_;
  int ticks_ = 0;
};

COMPAGE_COMPONENT(hello, Hello, "greets at a fixed rate")
