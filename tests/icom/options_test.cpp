// Topic options: parsing from configuration strings and validation.

#include <gtest/gtest.h>

#include "icom/icom.hpp"

namespace {

using namespace std::chrono_literals;

TEST(TopicOptions, ParsesEnumerations) {
  EXPECT_EQ(icom::parse_transport("shm"), icom::Transport::shm);
  EXPECT_EQ(icom::parse_transport(" auto "), icom::Transport::automatic);
  EXPECT_EQ(icom::parse_policy("block"), icom::Policy::block);
  EXPECT_EQ(icom::parse_wait_strategy("busy_poll"), icom::WaitStrategy::busy_poll);
  EXPECT_EQ(icom::parse_pattern("push_pull"), icom::Pattern::push_pull);
  EXPECT_EQ(icom::to_string(icom::Transport::automatic), "auto");
}

TEST(TopicOptions, BadValueNamesItAndTheAllowedOnes) {
  try {
    (void)icom::parse_transport("tcp");
    FAIL() << "no exception";
  } catch (const icom::Error& error) {
    const std::string message = error.what();
    EXPECT_NE(message.find("'tcp'"), std::string::npos) << message;
    EXPECT_NE(message.find("inproc, shm, dds, auto"), std::string::npos) << message;
  }
}

TEST(TopicOptions, ParsesSizesAndDurations) {
  EXPECT_EQ(icom::parse_size("4096"), 4096u);
  EXPECT_EQ(icom::parse_size("64KiB"), 65536u);
  EXPECT_EQ(icom::parse_size("1.5 MB"), 1'500'000u);
  EXPECT_EQ(icom::parse_size("2MiB"), 2u << 20);
  EXPECT_THROW((void)icom::parse_size("12 parsecs"), icom::Error);
  EXPECT_THROW((void)icom::parse_size("-1"), icom::Error);
  EXPECT_EQ(icom::parse_duration("250ms"), 250ms);
  EXPECT_EQ(icom::parse_duration("2s"), 2s);
  EXPECT_EQ(icom::parse_duration("0"), 0s);
  EXPECT_THROW((void)icom::parse_duration("5"), icom::Error);
}

// The one grammar of durations (compage's parameters use it too): every unit, and the refusals.
TEST(TopicOptions, DurationsTakeEveryUnit) {
  EXPECT_EQ(icom::parse_duration("7ns"), 7ns);
  EXPECT_EQ(icom::parse_duration("7us"), 7us);
  EXPECT_EQ(icom::parse_duration("7\xC2\xB5s"), 7us);
  EXPECT_EQ(icom::parse_duration("7ms"), 7ms);
  EXPECT_EQ(icom::parse_duration("7 s"), 7s);
  EXPECT_EQ(icom::parse_duration("1min"), 60s);
  EXPECT_EQ(icom::parse_duration("1.5h"), 5400s);
  EXPECT_EQ(icom::parse_duration("1e3us"), 1ms);
  const auto message = [](std::string_view text) {
    try {
      (void)icom::parse_duration(text);
    } catch (const icom::Error& error) {
      return std::string(error.what());
    }
    return std::string("accepted");
  };
  EXPECT_EQ(message("5"), "'5' has no unit (write e.g. 5ms or 5s; units: ns, us, ms, s, min, h)");
  EXPECT_EQ(message("5m"), "'5m': unknown unit 'm' (units: ns, us, ms, s, min, h)");
  EXPECT_EQ(message("-5ms"), "'-5ms': a duration cannot be negative");
  EXPECT_EQ(message("ms"), "'ms' is not a duration (write a number and a unit: 10ms, 1.5s)");
  EXPECT_EQ(message("1.2.3ms"), "'1.2.3' is not a number");
  EXPECT_EQ(message("1e300h"), "'1e300h' is too long a duration");
  icom::TopicOptions options{.name = "t"};
  icom::set_option(options, "block_timeout", "1min");
  EXPECT_EQ(options.block_timeout, 60s);
}

TEST(TopicOptions, SizesTakeEveryUnit) {
  EXPECT_EQ(icom::parse_size("3B"), 3u);
  EXPECT_EQ(icom::parse_size("3KiB"), 3u << 10);
  EXPECT_EQ(icom::parse_size("3K"), 3u << 10);
  EXPECT_EQ(icom::parse_size("3M"), 3u << 20);
  EXPECT_EQ(icom::parse_size("3GiB"), std::size_t{3} << 30);
  EXPECT_EQ(icom::parse_size("3G"), std::size_t{3} << 30);
  EXPECT_EQ(icom::parse_size("3k"), 3'000u);
  EXPECT_EQ(icom::parse_size("3kB"), 3'000u);
  EXPECT_EQ(icom::parse_size("3MB"), 3'000'000u);
  EXPECT_EQ(icom::parse_size("3GB"), 3'000'000'000u);
  EXPECT_THROW((void)icom::parse_size("2PB"), icom::Error);
}

// One table per section: each key documented, set by set_option(), listed by option_keys().
TEST(TopicOptions, KeyTablesAreWhatSetOptionAccepts) {
  std::string listed;
  for (const auto& entry : icom::topic_keys()) {
    EXPECT_FALSE(entry.doc.empty()) << entry.key;
    listed += (listed.empty() ? "" : ", ") + std::string(entry.key);
  }
  EXPECT_EQ(listed, icom::option_keys());
  icom::TopicOptions options{.name = "t"};
  icom::set_option(options, "depth", "7");
  EXPECT_EQ(options.depth, 7u);
  std::string dds_listed;
  for (const auto& entry : icom::dds_keys()) {
    EXPECT_FALSE(entry.doc.empty()) << entry.key;
    dds_listed += (dds_listed.empty() ? "" : ", ") + std::string(entry.key);
  }
  EXPECT_EQ(dds_listed, icom::dds_option_keys());
  EXPECT_EQ(
      dds_listed,
      "domain_id, interfaces, peers, multicast, max_participants, fragment_size, socket_buffer, config, "
      "match_grace");
  try {
    icom::DdsSettings settings;
    icom::set_dds_option(settings, "domian_id", "3");
    FAIL() << "no exception";
  } catch (const icom::Error& error) {
    EXPECT_EQ(std::string(error.what()), "dds key 'domian_id': unknown key (allowed: " + dds_listed + ")");
  }
}

TEST(TopicOptions, SetOptionByKey) {
  icom::TopicOptions options{.name = "stereo/raw"};
  icom::set_option(options, "transport", "shm");
  icom::set_option(options, "depth", "3");
  icom::set_option(options, "policy", "block");
  icom::set_option(options, "max_payload", "9MiB");
  icom::set_option(options, "wait", "spin_then_block");
  icom::set_option(options, "block_timeout", "20ms");
  EXPECT_EQ(options.transport, icom::Transport::shm);
  EXPECT_EQ(options.depth, 3u);
  EXPECT_EQ(options.policy, icom::Policy::block);
  EXPECT_EQ(options.max_payload, 9u << 20);
  EXPECT_EQ(options.wait, icom::WaitStrategy::spin_then_block);
  EXPECT_EQ(options.block_timeout, 20ms);
  try {
    icom::set_option(options, "colour", "blue");
    FAIL() << "no exception";
  } catch (const icom::Error& error) {
    const std::string message = error.what();
    EXPECT_NE(message.find("stereo/raw"), std::string::npos) << message;
    EXPECT_NE(message.find("colour"), std::string::npos) << message;
  }
  EXPECT_THROW(icom::set_option(options, "depth", "two"), icom::Error);
}

TEST(TopicOptions, ValidateRejectsOutOfRange) {
  EXPECT_THROW((icom::TopicOptions{.name = ""}.validate()), icom::Error);
  EXPECT_THROW((icom::TopicOptions{.name = "a", .depth = 0}.validate()), icom::Error);
  EXPECT_NO_THROW((icom::TopicOptions{.name = "a"}.validate()));
}

TEST(Result, HoldsValueOrError) {
  icom::Result<int> good(7);
  ASSERT_TRUE(good);
  EXPECT_EQ(*good, 7);
  icom::Result<int> bad(icom::Errc::timeout, "cam/raw");
  ASSERT_FALSE(bad.ok());
  EXPECT_EQ(bad.error(), icom::Errc::timeout);
  EXPECT_EQ(bad.error().message(), "topic 'cam/raw': timed out");
  icom::Result<void> done;
  EXPECT_TRUE(done.ok());
}

struct Unnamed {
  int a;
};

TEST(MessageTraits, DefaultNameComesFromTheCompiler) {
  EXPECT_EQ(icom::MessageTraits<Unnamed>::name, "{anonymous}::Unnamed");
  EXPECT_EQ(icom::MessageTraits<icom::Frame>::name, "icom::Frame");
}

}  // namespace
