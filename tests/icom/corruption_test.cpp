// Corrupted segments: whatever is scribbled over a segment, endpoints report Errc::corrupt
// or throw icom::Error; they never crash or read outside the segment (run under ASan).

#include <fcntl.h>
#include <gtest/gtest.h>
#include <sys/mman.h>
#include <sys/stat.h>
#include <unistd.h>

#include <cstring>
#include <random>

#include "layout.hpp"  // white-box: where to scribble
#include "test_support.hpp"

namespace {

using namespace std::chrono_literals;
using icom::Errc;
using icom_test::Pose;
namespace layout = icom::internal;

// A second, independent mapping of a topic's segment: the scribbler's view.
class Scribbler {
 public:
  explicit Scribbler(const std::string& name) : name_(name) {
    const int fd = ::shm_open(name.c_str(), O_RDWR, 0);
    EXPECT_GE(fd, 0) << name;
    struct stat info {};
    ::fstat(fd, &info);
    size_ = static_cast<std::size_t>(info.st_size);
    base_ = static_cast<std::byte*>(::mmap(nullptr, size_, PROT_READ | PROT_WRITE, MAP_SHARED, fd, 0));
    ::close(fd);
  }
  ~Scribbler() {
    ::munmap(base_, size_);
    ::shm_unlink(name_.c_str());  // a corrupted segment is never unlinked by its users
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
  // Everything after the mutex: participant table, hold matrix, lanes and slots.
  auto pub = domain.publisher<Pose>(topic("fuzz"));
  auto sub = domain.subscriber<Pose>(topic("fuzz"));
  Scribbler scribbler(domain.segment_name("fuzz"));
  const std::size_t begin = layout::round_up(sizeof(layout::SegmentHeader), layout::cache_line);
  std::mt19937_64 random(12345);
  for (int round = 0; round < 300; ++round) {
    const std::size_t at = begin + random() % (scribbler.size() - begin - 8);
    const std::uint64_t junk = random();
    std::memcpy(scribbler.base() + at, &junk, 1 + random() % 8);
    (void)pub.publish(Pose{});
    if (auto sample = sub.try_receive()) {
      volatile std::uint64_t id = sample.value()->id;
      (void)id;
    }
  }
  SUCCEED();
}

}  // namespace
