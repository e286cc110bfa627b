// ReorderBuffer: order restored, bounded, gaps given up after the timeout, late items refused.

#include <gtest/gtest.h>

#include "reorder_buffer.hpp"

namespace {

using Buffer = stereo::pipeline::ReorderBuffer<int>;
using namespace std::chrono_literals;

TEST(ReorderBuffer, ReleasesInSequenceOrder) {
  Buffer b(4, 1s);
  const auto t = Buffer::Clock::now();
  EXPECT_TRUE(b.push(2, 20, t));
  EXPECT_FALSE(b.pop(t)) << "1 is still expected";
  EXPECT_TRUE(b.push(1, 10, t));
  EXPECT_EQ(b.pop(t)->second, 10);
  EXPECT_EQ(b.pop(t)->second, 20);
  EXPECT_FALSE(b.pop(t));
  EXPECT_EQ(b.reordered(), 1u);
  EXPECT_EQ(b.gaps(), 0u);
}

TEST(ReorderBuffer, GivesUpAGapAfterTheTimeout) {
  Buffer b(4, 100ms);
  const auto t = Buffer::Clock::now();
  b.push(2, 20, t);
  EXPECT_FALSE(b.pop(t + 50ms));
  ASSERT_TRUE(b.deadline());
  EXPECT_EQ(*b.deadline(), t + 100ms);
  EXPECT_EQ(b.pop(t + 100ms)->first, 2u);
  EXPECT_EQ(b.gaps(), 1u);
  EXPECT_FALSE(b.push(1, 10, t + 200ms)) << "1 comes too late";
  EXPECT_EQ(b.late(), 1u);
}

TEST(ReorderBuffer, GivesUpAGapWhenFull) {
  Buffer b(2, 1h);
  const auto t = Buffer::Clock::now();
  b.push(3, 30, t);
  EXPECT_FALSE(b.pop(t));
  b.push(4, 40, t);
  EXPECT_EQ(b.pop(t)->first, 3u);
  EXPECT_EQ(b.pop(t)->first, 4u);
  EXPECT_EQ(b.gaps(), 2u);
  EXPECT_EQ(b.next_expected(), 5u);
}

TEST(ReorderBuffer, DuplicatesAreRefusedAndDrainingKeepsOrder) {
  Buffer b(8, 1h);
  b.push(5, 50);
  EXPECT_FALSE(b.push(5, 51));
  b.push(3, 30);
  EXPECT_EQ(b.pop_any()->first, 3u);
  EXPECT_EQ(b.pop_any()->first, 5u);
  EXPECT_TRUE(b.empty());
}

}  // namespace
