// CountedTransport: arrivals counted without taking frames, handed out in order, error frames
// not counted, the ring's overflow reported, allocation-free after construction.
#include "foresight/drivers/counted_transport.hpp"
#include "foresight/drivers/virtual_can_bus.hpp"

#include "alloc_counter.hpp"

#include <gtest/gtest.h>

namespace foresight::drivers {
namespace {

CanFrame Frame(std::uint32_t id, std::uint8_t value) {
  CanFrame f;
  f.id = id;
  f.dlc = 1;
  f.data[0] = value;
  return f;
}

TEST(CountedTransport, CountsArrivalsAndHandsThemOutInOrder) {
  VirtualCanBus bus;
  VirtualCanPort& peer = bus.AddPort();
  VirtualCanPort& local = bus.AddPort();
  CountedTransport counted(local, -1, 4);
  for (std::uint8_t i = 0; i < 3; ++i) peer.Send(Frame(0x181, i));
  bus.AdvanceTo(1'000'000);
  EXPECT_EQ(counted.frames_arrived(), 0u);
  // Everything waiting is in; nothing has been handed out yet.
  EXPECT_TRUE(counted.AwaitArrived(3, MonotonicNowNs() + 1'000'000));
  EXPECT_EQ(counted.frames_arrived(), 3u);
  CanFrame f;
  for (std::uint8_t i = 0; i < 3; ++i) {
    ASSERT_EQ(counted.Receive(f), ReceiveStatus::kFrame);
    EXPECT_EQ(f.data[0], i);
  }
  EXPECT_EQ(counted.Receive(f), ReceiveStatus::kEmpty);
  // Not there by the deadline: false, and no wait past it.
  EXPECT_FALSE(counted.AwaitArrived(4, MonotonicNowNs()));
  counted.Send(Frame(0x201, 7));
  EXPECT_EQ(counted.frames_sent(), 1u);
}

TEST(CountedTransport, ErrorFramesAreHandedOutButNotCounted) {
  VirtualCanBus bus;
  bus.AddPort();
  VirtualCanPort& local = bus.AddPort();
  CountedTransport counted(local, -1);
  bus.SetBusOff(true);
  bus.AdvanceTo(1'000'000);
  ASSERT_TRUE(counted.Pump());
  EXPECT_EQ(counted.frames_arrived(), 0u);
  CanFrame f;
  ASSERT_EQ(counted.Receive(f), ReceiveStatus::kFrame);
  EXPECT_TRUE(f.error);
}

TEST(CountedTransport, AFullRingCountsTheOverflowAsDropped) {
  VirtualCanBus bus;
  VirtualCanPort& peer = bus.AddPort();
  VirtualCanPort& local = bus.AddPort();
  CountedTransport counted(local, -1, 2);
  for (std::uint8_t i = 0; i < 5; ++i) peer.Send(Frame(0x181, i));
  bus.AdvanceTo(2'000'000);
  const foresight::testing::AllocationGuard allocations;
  ASSERT_TRUE(counted.Pump());
  EXPECT_EQ(allocations.count(), 0u);
  EXPECT_EQ(counted.frames_arrived(), 5u);
  EXPECT_EQ(counted.stats().rx_dropped, 3u);
}

}  // namespace
}  // namespace foresight::drivers
