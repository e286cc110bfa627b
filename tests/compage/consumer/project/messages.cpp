// The consumer's generated type and the shipped ones, from the installed package: compiling
// this file is the check (run_consumer_test.sh).
#include <consumer_msgs/msg/Greeting.hpp>
#include <geometry_msgs/msg/PoseStamped.hpp>
#include <type_traits>

static_assert(std::is_same_v<decltype(consumer_msgs::msg::Greeting::header), std_msgs::msg::Header>);
static_assert(std::is_same_v<decltype(consumer_msgs::msg::Greeting::text), std::string>);
static_assert(consumer_msgs::msg::Greeting{}.count == 1);
static_assert(icom::idl::Traits<consumer_msgs::msg::Greeting>::ros2_name == "consumer_msgs::msg::dds_::Greeting_");
static_assert(icom::idl::Traits<geometry_msgs::msg::PoseStamped>::name == "geometry_msgs::msg::PoseStamped");
static_assert(std::is_trivially_copyable_v<geometry_msgs::msg::Pose>);
