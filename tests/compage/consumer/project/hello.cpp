// A component built against the installed compage package.
#include <compage/component.hpp>
#include <consumer_msgs/msg/Greeting.hpp>  // generated from msg/consumer_msgs/msg/Greeting.idl

class Hello : public compage::PeriodicComponent {
 public:
  static compage::Schema parameters() { return {compage::Parameter::string("greeting", "hello", "what to say")}; }
  explicit Hello(compage::Context& ctx) : PeriodicComponent(ctx), greeting_(param<std::string>("greeting")) {}
  ~Hello() override {
    log().info("said '{}' {} times", greeting_, ticks_);
    // Generated types register themselves when the plugin loads.
    auto type = icom::idl::find_type(icom::idl::Traits<consumer_msgs::msg::Greeting>::ros2_name);
    log().info("{} is registered: {}", icom::idl::Traits<consumer_msgs::msg::Greeting>::name, type != nullptr);
  }
  void step() override { log().info("{} #{}", greeting_, ++ticks_); }

 private:
  std::string greeting_;
  int ticks_ = 0;
};

COMPAGE_COMPONENT(hello, Hello, "greets at a fixed rate")
