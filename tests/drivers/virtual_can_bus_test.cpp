#include "foresight/drivers/virtual_can_bus.hpp"

#include <gtest/gtest.h>

#include <bit>

namespace foresight::drivers {
namespace {

struct BusPair {
  explicit BusPair(const VirtualBusOptions& options = {}) : bus(options), a(bus.AddPort()), b(bus.AddPort()) {}
  VirtualCanBus bus;
  VirtualCanPort& a;
  VirtualCanPort& b;
};

int Drain(VirtualCanPort& port) {
  int n = 0;
  CanFrame f;
  while (port.Receive(f) == ReceiveStatus::kFrame) ++n;
  return n;
}

TEST(VirtualCanBus, DeliversAtTheEndOfTransmissionToOtherPortsOnly) {
  BusPair p;
  const CanFrame sent = MakeFrame(0x181, {1, 2, 3, 4, 5, 6, 7, 8});
  EXPECT_EQ(p.a.Send(sent), SendStatus::kSent);
  // 8 data bytes: 135 bits with worst-case stuffing, 135 us at 1 Mbit/s.
  p.bus.AdvanceTo(134'999);
  CanFrame got;
  EXPECT_EQ(p.b.Receive(got), ReceiveStatus::kEmpty);
  p.bus.AdvanceTo(135'000);
  ASSERT_EQ(p.b.Receive(got), ReceiveStatus::kFrame);
  EXPECT_EQ(got, sent);
  EXPECT_EQ(got.timestamp_ns, 135'000);
  EXPECT_EQ(p.a.Receive(got), ReceiveStatus::kEmpty);
}

TEST(VirtualCanBus, SerialisesFramesOnTheWire) {
  BusPair p;
  p.a.Send(MakeFrame(0x1, {}));
  p.b.Send(MakeFrame(0x2, {}));
  p.bus.AdvanceTo(1'000'000);
  CanFrame got;
  ASSERT_EQ(p.b.Receive(got), ReceiveStatus::kFrame);
  EXPECT_EQ(got.timestamp_ns, 55'000);
  ASSERT_EQ(p.a.Receive(got), ReceiveStatus::kFrame);
  EXPECT_EQ(got.timestamp_ns, 110'000);
}

TEST(VirtualCanBus, FiltersSelectIds) {
  BusPair p;
  p.b.SetFilters({{0x180, 0x780}});
  p.a.Send(MakeFrame(0x181, {}));
  p.a.Send(MakeFrame(0x201, {}));
  p.bus.AdvanceTo(1'000'000);
  CanFrame got;
  ASSERT_EQ(p.b.Receive(got), ReceiveStatus::kFrame);
  EXPECT_EQ(got.id, 0x181u);
  EXPECT_EQ(p.b.Receive(got), ReceiveStatus::kEmpty);
}

TEST(VirtualCanBus, FullControllerQueueBacksUpInOrderAndNothingIsLost) {
  BusPair p;
  // 10 controller slots: the next 5 wait in the back-pressure queue.
  for (std::uint8_t i = 0; i < 15; ++i) {
    EXPECT_EQ(p.a.Send(MakeFrame(i, {i})), i < 10 ? SendStatus::kSent : SendStatus::kQueued);
  }
  EXPECT_EQ(p.a.stats().tx_queued, 5u);
  for (int t = 1; t <= 20; ++t) p.bus.AdvanceTo(t * 100'000);
  CanFrame got;
  for (std::uint32_t i = 0; i < 15; ++i) {
    ASSERT_EQ(p.b.Receive(got), ReceiveStatus::kFrame);
    EXPECT_EQ(got.id, i);
  }
  EXPECT_EQ(p.a.stats().tx_frames, 15u);
}

TEST(VirtualCanBus, InjectedTxQueueFullIsReportedNeverSilent) {
  VirtualBusOptions options;
  options.backlog_capacity = 4;
  BusPair p(options);
  p.a.SetTxBlocked(true);
  for (int i = 0; i < 4; ++i) EXPECT_EQ(p.a.Send(MakeFrame(0x100, {})), SendStatus::kQueued);
  EXPECT_EQ(p.a.Send(MakeFrame(0x100, {})), SendStatus::kQueueFull);
  EXPECT_EQ(p.a.stats().tx_rejected, 1u);
  p.a.SetTxBlocked(false);
  p.bus.AdvanceTo(1'000'000);
  p.bus.AdvanceTo(2'000'000);
  EXPECT_EQ(Drain(p.b), 4);
}

TEST(VirtualCanBus, DropProbabilityLosesFramesDeterministically) {
  auto received = [](std::uint64_t seed) {
    VirtualBusOptions options;
    options.seed = seed;
    BusPair p(options);
    p.bus.SetFaults({0.1, 0.0, 0.0, 0});
    int n = 0;
    for (int i = 0; i < 1000; ++i) {
      p.a.Send(MakeFrame(0x10, {}));
      p.bus.AdvanceTo((i + 1) * 100'000);
      n += Drain(p.b);
    }
    return n;
  };
  const int n = received(7);
  EXPECT_EQ(n, received(7));
  EXPECT_GT(n, 850);
  EXPECT_LT(n, 950);
}

TEST(VirtualCanBus, CorruptionFlipsExactlyOneDataBit) {
  BusPair p;
  p.bus.SetFaults({0.0, 1.0, 0.0, 0});
  const CanFrame sent = MakeFrame(0x10, {0, 0, 0, 0});
  p.a.Send(sent);
  p.bus.AdvanceTo(1'000'000);
  CanFrame got;
  ASSERT_EQ(p.b.Receive(got), ReceiveStatus::kFrame);
  int flipped = 0;
  for (std::size_t i = 0; i < 4; ++i) flipped += std::popcount(static_cast<unsigned>(got.data[i] ^ sent.data[i]));
  EXPECT_EQ(flipped, 1);
}

TEST(VirtualCanBus, ReorderDeliversAfterTheNextFrame) {
  BusPair p;
  p.bus.SetFaults({0.0, 0.0, 1.0, 0});
  p.a.Send(MakeFrame(0x1, {}));
  p.bus.SetFaults({});
  p.a.Send(MakeFrame(0x2, {}));
  p.bus.AdvanceTo(1'000'000);
  CanFrame got;
  ASSERT_EQ(p.b.Receive(got), ReceiveStatus::kFrame);
  EXPECT_EQ(got.id, 0x2u);
  ASSERT_EQ(p.b.Receive(got), ReceiveStatus::kFrame);
  EXPECT_EQ(got.id, 0x1u);
}

TEST(VirtualCanBus, DelayAddsLatency) {
  BusPair p;
  p.bus.SetFaults({0.0, 0.0, 0.0, 500'000});
  p.a.Send(MakeFrame(0x1, {}));
  p.bus.AdvanceTo(400'000);
  EXPECT_EQ(Drain(p.b), 0);
  p.bus.AdvanceTo(555'000);
  EXPECT_EQ(Drain(p.b), 1);
}

TEST(VirtualCanBus, BusOffRefusesSendsAndReportsStateChanges) {
  BusPair p;
  p.bus.SetBusOff(true);
  CanFrame got;
  ASSERT_EQ(p.a.Receive(got), ReceiveStatus::kFrame);
  EXPECT_TRUE(got.error);
  EXPECT_EQ(p.a.stats().state, BusState::kBusOff);
  EXPECT_EQ(p.a.stats().bus_off_events, 1u);
  EXPECT_EQ(p.a.Send(MakeFrame(0x1, {})), SendStatus::kBusOff);
  p.bus.SetBusOff(false);
  ASSERT_EQ(p.a.Receive(got), ReceiveStatus::kFrame);
  EXPECT_EQ(p.a.stats().state, BusState::kErrorActive);
  EXPECT_EQ(p.a.stats().restarts, 1u);
  EXPECT_EQ(p.a.Send(MakeFrame(0x1, {})), SendStatus::kSent);
}

TEST(VirtualCanBus, ReceiveRingOverflowIsCountedAsDropped) {
  VirtualBusOptions options;
  options.rx_capacity = 4;
  BusPair p(options);
  for (int i = 0; i < 6; ++i) p.a.Send(MakeFrame(0x1, {}));
  p.bus.AdvanceTo(10'000'000);
  EXPECT_EQ(Drain(p.b), 4);
  EXPECT_EQ(p.b.stats().rx_dropped, 2u);
}

}  // namespace
}  // namespace foresight::drivers
