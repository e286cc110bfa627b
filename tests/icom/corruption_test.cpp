// Corrupted segments: whatever is scribbled over a segment, endpoints report Errc::corrupt
// or throw icom::Error; they never crash or read outside the segment (run under ASan).

#include <fcntl.h>
#include <gtest/gtest.h>
#include <sys/mman.h>
#include <sys/stat.h>
#include <unistd.h>

#include <cstddef>
#include <cstring>
#include <random>

#include "channel/layout.hpp"  // white-box: where to scribble
#include "peer_process.hpp"
#include "test_support.hpp"

namespace {

using namespace std::chrono_literals;
using icom::Errc;
using icom_test::PeerProcess;
using icom_test::Pose;
namespace layout = icom::internal;

// A second, independent mapping of a topic's segment: the scribbler's view.
class Scribbler {
 public:
  // `remove`: unlink the segment when done (false: leave it to icom, as a crash would).
  explicit Scribbler(const std::string& name, bool remove = true) : name_(name), remove_(remove) {
    const int fd = ::open(name.c_str(), O_RDWR | O_CLOEXEC);
    EXPECT_GE(fd, 0) << name;
    struct stat info {};
    ::fstat(fd, &info);
    size_ = static_cast<std::size_t>(info.st_size);
    base_ = static_cast<std::byte*>(::mmap(nullptr, size_, PROT_READ | PROT_WRITE, MAP_SHARED, fd, 0));
    ::close(fd);
  }
  ~Scribbler() {
    ::munmap(base_, size_);
    if (remove_) ::unlink(name_.c_str());  // a corrupted segment is never unlinked by its users
  }
  layout::SegmentHeader& header() { return *reinterpret_cast<layout::SegmentHeader*>(base_); }
  layout::Geometry geometry() {
    layout::Geometry g;
    g.pattern = header().pattern;
    g.policy = header().policy;
    g.depth = header().depth;
    g.slot_count = header().slot_count;
    g.participant_capacity = header().participant_capacity;
    g.lane_count = header().lane_count;
    g.message_size[0] = header().message_size[0];
    g.message_size[1] = header().message_size[1];
    EXPECT_TRUE(g.derive());
    return g;
  }
  layout::SlotHeader& slot(std::uint32_t index) {
    const auto g = geometry();
    return *reinterpret_cast<layout::SlotHeader*>(base_ + g.lane_offset[0] + sizeof(layout::LaneHeader) +
                                                   index * g.slot_stride[0]);
  }
  std::byte* base() { return base_; }
  std::size_t size() const { return size_; }

 private:
  std::string name_;
  bool remove_;
  std::byte* base_ = nullptr;
  std::size_t size_ = 0;
};

class Corruption : public ::testing::Test {
 protected:
  icom::TopicOptions topic(const std::string& name) const {
    return icom::TopicOptions{.name = name, .transport = icom::Transport::shm, .block_timeout = 50ms};
  }
  icom::Domain domain{icom_test::unique_system("corrupt")};
};

TEST_F(Corruption, BadMagicStopsEndpointsAndRefusesAttach) {
  auto pub = domain.publisher<Pose>(topic("magic"));
  auto sub = domain.subscriber<Pose>(topic("magic"));
  Scribbler scribbler(domain.segment_name("magic"));
  scribbler.header().magic.store(0x0123456789abcdefULL);
  EXPECT_EQ(pub.publish(Pose{}).error(), Errc::corrupt);
  EXPECT_EQ(sub.try_receive().error(), Errc::corrupt);
  try {
    (void)domain.subscriber<Pose>(topic("magic"));
    FAIL() << "attached to a corrupt segment";
  } catch (const icom::Error& error) {
    EXPECT_NE(std::string(error.what()).find("magic"), std::string::npos) << error.what();
  }
}

// A corrupt segment whose processes are all gone is replaced like a stale one (issue 14:
// every later start failed with "bad magic" until someone removed the file by hand).
// Whether anyone uses it is the kernel's word (a flock each attached process holds), not
// the scribbled header's.
TEST_F(Corruption, CorruptSegmentOfADeadRunIsReplaced) {
  for (const std::string& scribble :
       {std::string("magic"), std::string("geometry"), std::string("version")}) {
    const std::string name = "dead-" + scribble;
    PeerProcess writer(
        {"publish", "system=" + domain.system(), "topic=" + name, "count=1", "delay_ms=100000"});
    ASSERT_TRUE(writer.expect("done"));
    writer.kill9();
    {
      Scribbler scribbler(domain.segment_name(name), false);
      if (scribble == "magic") scribbler.header().magic.store(0x0123456789abcdefULL);
      if (scribble == "geometry") scribbler.header().slot_count = 1'000'000;
      if (scribble == "version") scribbler.header().version = 77;
    }
    {
      auto sub = domain.subscriber<Pose>(topic(name));
      auto pub = domain.publisher<Pose>(topic(name));
      ASSERT_TRUE(pub.publish(Pose{0, 0, 0, 5}).ok()) << scribble;
      EXPECT_EQ(sub.receive(1s).value()->id, 5u) << scribble;
    }
    EXPECT_FALSE(icom_test::segment_exists(domain, name)) << scribble;
  }
}

// One that a live process still uses is refused with the file and the command that removes it.
TEST_F(Corruption, CorruptSegmentInUseNamesTheFileAndHowToRemoveIt) {
  PeerProcess writer({"publish", "system=" + domain.system(), "topic=live", "count=1", "delay_ms=100000"});
  ASSERT_TRUE(writer.expect("done"));
  const std::string path = domain.segment_name("live");
  Scribbler scribbler(path);
  auto refused = [&](const std::string& why) {
    try {
      (void)domain.subscriber<Pose>(topic("live"));
      return std::string("attached");
    } catch (const icom::Error& error) {
      const std::string message = error.what();
      if (message.find("rm '" + path + "'") == std::string::npos || message.find(why) == std::string::npos)
        return message;
      return std::string();
    }
  };
  const std::uint32_t slots = scribbler.header().slot_count;
  scribbler.header().magic.store(0x0123456789abcdefULL);
  EXPECT_EQ(refused("bad magic"), "");
  scribbler.header().magic.store(layout::segment_magic);
  scribbler.header().slot_count = 1'000'000;
  EXPECT_EQ(refused("out of range"), "");
  scribbler.header().slot_count = slots;
  EXPECT_NO_THROW((void)domain.subscriber<Pose>(topic("live")));  // repaired by hand: attaches again
  writer.kill9();
}

TEST_F(Corruption, ScribbledGeometryIsRefusedAtAttachAndIgnoredByAttachedEndpoints) {
  auto pub = domain.publisher<Pose>(topic("geometry"));
  auto sub = domain.subscriber<Pose>(topic("geometry"));
  Scribbler scribbler(domain.segment_name("geometry"));
  scribbler.header().slot_count = 1'000'000;
  scribbler.header().message_size[0] = ~0ULL;
  EXPECT_THROW((void)domain.subscriber<Pose>(topic("geometry")), icom::Error);
  // Attached endpoints use the geometry they validated when they attached.
  ASSERT_TRUE(pub.publish(Pose{0, 0, 0, 3}).ok());
  EXPECT_EQ(sub.receive(1s).value()->id, 3u);
}

TEST_F(Corruption, ScribbledSlotStatesSizesAndOwnersGiveCorrupt) {
  auto pub = domain.publisher<Pose>(topic("slots"));
  auto sub = domain.subscriber<Pose>(topic("slots"));
  ASSERT_TRUE(pub.publish(Pose{}).ok());
  Scribbler scribbler(domain.segment_name("slots"));
  auto& slot = scribbler.slot(0);
  const layout::SlotHeader saved = slot;
  slot.state = 0xdeadbeef;
  EXPECT_EQ(sub.try_receive().error(), Errc::corrupt);
  EXPECT_EQ(pub.publish(Pose{}).error(), Errc::corrupt);
  slot = saved;
  slot.size = 1ULL << 40;
  EXPECT_EQ(sub.try_receive().error(), Errc::corrupt);
  slot = saved;
  slot.state = static_cast<std::uint32_t>(layout::SlotState::loaned);
  slot.owner = 999'999;
  EXPECT_EQ(pub.loan().error(), Errc::corrupt);
  slot = saved;
  EXPECT_TRUE(sub.try_receive().ok());  // repaired by hand: works again
}

TEST_F(Corruption, ScribbledFrameHeaderGivesCorrupt) {
  auto options = topic("frame");
  options.max_payload = 4096;
  auto pub = domain.publisher<icom::Frame>(options);
  auto sub = domain.subscriber<icom::Frame>(options);
  ASSERT_TRUE(pub.publish(icom::FrameHeader{}, std::vector<std::byte>(100)).ok());
  Scribbler scribbler(domain.segment_name("frame"));
  for (std::uint32_t s = 0; s < scribbler.geometry().slot_count; ++s) {
    auto& slot = scribbler.slot(s);
    if (slot.state == static_cast<std::uint32_t>(layout::SlotState::queued)) {
      reinterpret_cast<icom::FrameHeader*>(reinterpret_cast<std::byte*>(&slot) + sizeof(layout::SlotHeader))->payload_size =
          1ULL << 50;
    }
  }
  EXPECT_EQ(sub.try_receive().error(), Errc::corrupt);
}

TEST_F(Corruption, RandomScribblesNeverCrash) {
  // Everything after the header: participant table, hold matrix, lanes and slots.
  auto pub = domain.publisher<Pose>(topic("fuzz"));
  auto sub = domain.subscriber<Pose>(topic("fuzz"));
  Scribbler scribbler(domain.segment_name("fuzz"));
  const std::size_t begin = layout::round_up(sizeof(layout::SegmentHeader), layout::cache_line);
  std::mt19937_64 random(12345);
  for (int round = 0; round < 300; ++round) {
    const std::size_t at = begin + random() % (scribbler.size() - begin - 8);
    const std::uint64_t junk = random();
    std::memcpy(scribbler.base() + at, &junk, 1 + random() % 8);
    // Each call either works or says the segment is corrupt (try_receive: or that nothing
    // is there, Errc::timeout); none crashes, hangs or reads outside the segment.
    if (auto sent = pub.publish(Pose{}); !sent) {
      EXPECT_EQ(sent.error().code(), Errc::corrupt) << "round " << round << ": " << sent.error().message();
    }
    if (auto sample = sub.try_receive()) {
      volatile std::uint64_t id = sample.value()->id;
      (void)id;
    } else {
      EXPECT_TRUE(sample.error().code() == Errc::corrupt || sample.error().code() == Errc::timeout)
          << "round " << round << ": " << sample.error().message();
    }
  }
}

// What a stray write (or another process) puts over the segment's lock may not kill anyone:
// the 20 bytes of issue 14 (plausible robust-mutex state: held by a thread that does not
// exist, with waiters; glibc aborted every process on it), then random garbage, over the
// lock of a segment shared with a live second process. Every call returns a result, and
// the second process carries on (a lock held by a dead thread is taken over).
TEST_F(Corruption, ScribbledLockNeverKillsAttachedProcesses) {
  const std::size_t lock_offset = offsetof(layout::SegmentHeader, lock);
  PeerProcess writer({"publish", "system=" + domain.system(), "topic=lock", "count=3000", "interval_us=500"});
  ASSERT_TRUE(writer.expect("ready"));
  auto options = topic("lock");  // the peer's shape: keep_latest, depth 2
  auto sub = domain.subscriber<Pose>(options);
  auto pub = domain.publisher<Pose>(options);
  ASSERT_TRUE(sub.receive(5s)) << "the peer publishes";
  Scribbler scribbler(domain.segment_name("lock"));
  const std::int32_t mutex_state[5] = {0x3ffffff0, 0, 0x3ffffff0, 1, 48};
  static_assert(sizeof(layout::SegmentHeader) >= offsetof(layout::SegmentHeader, lock) + sizeof mutex_state);
  std::memcpy(scribbler.base() + lock_offset, mutex_state, sizeof mutex_state);
  auto acceptable = [](icom::Errc code) { return code == Errc::timeout || code == Errc::corrupt; };
  for (int i = 0; i < 20; ++i) {
    if (auto sent = pub.publish(Pose{}); !sent) {
      EXPECT_TRUE(acceptable(sent.error().code())) << sent.error().message();
    }
    if (auto got = sub.receive(20ms); !got) {
      EXPECT_TRUE(acceptable(got.error().code())) << got.error().message();
    }
  }
  // Taken over: the lock works again for everyone.
  EXPECT_TRUE(pub.publish(Pose{0, 0, 0, 7}).ok());
  std::mt19937_64 random(4242);
  for (int round = 0; round < 100; ++round) {
    const std::uint64_t junk[3] = {random(), random(), random()};
    // At least the whole word: a byte or two over a free lock would name a low pid, likely a
    // live one (below), and every round would wait out the lock timeout.
    std::memcpy(scribbler.base() + lock_offset, junk, 4 + random() % 17);
    if (auto sent = pub.publish(Pose{}); !sent) {
      EXPECT_TRUE(acceptable(sent.error().code())) << sent.error().message();
    }
    if (auto got = sub.try_receive(); !got) {
      EXPECT_TRUE(acceptable(got.error().code())) << got.error().message();
    }
  }
  // The peer was neither killed nor stopped by it: it finishes its run (0) or reports an
  // error (3), never a signal.
  const int status = writer.wait(40s);
  EXPECT_TRUE(status == 0 || status == 3) << "peer exit status " << status;
  // A word naming a live thread (ours) that never lets go: a timeout, not a hang; then the
  // lock is free again and everything works.
  auto& word = scribbler.header().lock;
  word.store(static_cast<std::uint32_t>(::gettid()));
  EXPECT_EQ(pub.publish(Pose{}).error(), Errc::timeout);
  word.store(0);
  EXPECT_TRUE(pub.publish(Pose{0, 0, 0, 8}).ok());
}

}  // namespace
