#include "foresight/drivers/can_frame.hpp"

#include <gtest/gtest.h>

namespace foresight::drivers {
namespace {

TEST(CanFrame, MakeFrameSetsLengthAndExtendedFlag) {
  const CanFrame f = MakeFrame(0x123, {1, 2, 3});
  EXPECT_EQ(f.dlc, 3);
  EXPECT_FALSE(f.extended);
  EXPECT_EQ(f.data[2], 3);
  EXPECT_TRUE(MakeFrame(0x12345, {}).extended);
}

TEST(CanFrame, EqualityIgnoresTimestamp) {
  CanFrame a = MakeFrame(0x10, {9});
  CanFrame b = a;
  b.timestamp_ns = 42;
  EXPECT_EQ(a, b);
  b.data[0] = 8;
  EXPECT_FALSE(a == b);
}

TEST(FrameQueue, FifoWithFixedCapacity) {
  FrameQueue q(3);
  for (std::uint8_t i = 0; i < 3; ++i) EXPECT_TRUE(q.Push(MakeFrame(i, {})));
  EXPECT_TRUE(q.full());
  EXPECT_FALSE(q.Push(MakeFrame(9, {})));
  CanFrame f;
  ASSERT_TRUE(q.Pop(f));
  EXPECT_EQ(f.id, 0u);
  EXPECT_TRUE(q.Push(MakeFrame(3, {})));  // wraps around
  for (std::uint32_t expected = 1; expected <= 3; ++expected) {
    ASSERT_TRUE(q.Pop(f));
    EXPECT_EQ(f.id, expected);
  }
  EXPECT_FALSE(q.Pop(f));
}

}  // namespace
}  // namespace foresight::drivers
