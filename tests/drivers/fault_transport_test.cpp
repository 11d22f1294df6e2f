#include "foresight/drivers/fault_transport.hpp"

#include <gtest/gtest.h>
#include <linux/can/error.h>

#include <bit>
#include <limits>
#include <stdexcept>
#include <string>
#include <vector>

#include "alloc_counter.hpp"
#include "foresight/drivers/virtual_can_bus.hpp"

namespace foresight::drivers {
namespace {

constexpr std::int64_t kMs = 1'000'000;
constexpr std::int64_t kS = 1'000'000'000;

// Records what it is asked to send; refuses (kQueueFull) while `refuse` is set.
class FakeTransport final : public CanTransport {
 public:
  FakeTransport() { sent.reserve(20'000); }
  SendStatus Send(const CanFrame& frame) override {
    if (refuse) {
      ++stats_.tx_rejected;
      return SendStatus::kQueueFull;
    }
    sent.push_back(frame);
    ++stats_.tx_frames;
    return SendStatus::kSent;
  }
  ReceiveStatus Receive(CanFrame&) override { return ReceiveStatus::kEmpty; }
  void Flush() override {}
  const TransportStats& stats() const override { return stats_; }

  std::vector<CanFrame> sent;
  bool refuse = false;

 private:
  TransportStats stats_;
};

std::vector<std::uint32_t> Ids(const std::vector<CanFrame>& frames) {
  std::vector<std::uint32_t> ids;
  ids.reserve(frames.size());
  for (const CanFrame& f : frames) ids.push_back(f.id);
  return ids;
}

std::vector<std::uint32_t> ReceiveIds(VirtualCanPort& port) {
  std::vector<std::uint32_t> ids;
  CanFrame f;
  while (port.Receive(f) == ReceiveStatus::kFrame) ids.push_back(f.id);
  return ids;
}

CanFault Fault(CanFaultKind kind, std::int64_t start_ns, std::int64_t duration_ns, double rate = 0.0,
               std::int64_t delay_ns = 0) {
  return CanFault{kind, FaultWindow{start_ns, duration_ns}, rate, delay_ns};
}

CanFrame Numbered(std::uint32_t id) { return MakeFrame(id, {1, 2, 3, 4, 5, 6, 7, 8}); }

std::string ParseError(const std::string& text) {
  try {
    ParseCanFault(text, 0);
  } catch (const std::invalid_argument& e) {
    return e.what();
  }
  return "no error";
}

TEST(FaultTransport, NamesTheKinds) {
  EXPECT_STREQ(CanFaultName(CanFaultKind::kLoss), "can_loss");
  EXPECT_STREQ(CanFaultName(CanFaultKind::kDelay), "can_delay");
  EXPECT_STREQ(CanFaultName(CanFaultKind::kReorder), "can_reorder");
  EXPECT_STREQ(CanFaultName(CanFaultKind::kCorrupt), "can_corrupt");
  EXPECT_STREQ(CanFaultName(CanFaultKind::kBusOff), "bus_off");
  EXPECT_STREQ(CanFaultName(CanFaultKind::kTxFull), "tx_full");
}

TEST(FaultTransport, WindowIsHalfOpenAndNegativeDurationIsForever) {
  const FaultWindow w{10, 5};
  EXPECT_FALSE(w.Contains(9));
  EXPECT_TRUE(w.Contains(10));
  EXPECT_TRUE(w.Contains(14));
  EXPECT_FALSE(w.Contains(15));
  EXPECT_TRUE((FaultWindow{10, -1}.Contains(std::numeric_limits<std::int64_t>::max())));
  EXPECT_FALSE((FaultWindow{10, 0}.Contains(10)));
}

TEST(FaultTransport, LossActsOnlyInsideItsWindowAndSendStillSaysSent) {
  FakeTransport inner;
  FaultTransport ft(inner, {Fault(CanFaultKind::kLoss, 1 * kS, 1 * kS, 1.0)}, 1);
  ft.SetNow(kS / 2);
  EXPECT_FALSE(ft.active(CanFaultKind::kLoss));
  EXPECT_EQ(ft.Send(Numbered(1)), SendStatus::kSent);
  ft.SetNow(1 * kS);
  EXPECT_TRUE(ft.active(CanFaultKind::kLoss));
  EXPECT_EQ(ft.Send(Numbered(2)), SendStatus::kSent);
  ft.SetNow(2 * kS);
  EXPECT_FALSE(ft.active(CanFaultKind::kLoss));
  EXPECT_EQ(ft.Send(Numbered(3)), SendStatus::kSent);
  EXPECT_EQ(Ids(inner.sent), (std::vector<std::uint32_t>{1, 3}));
  EXPECT_EQ(ft.counters().lost, 1u);
  EXPECT_EQ(ft.first_injected_ns(CanFaultKind::kLoss), 1 * kS);
  EXPECT_EQ(ft.first_injected_ns(CanFaultKind::kDelay), -1);
}

TEST(FaultTransport, NothingIsActiveBeforeTheFirstSetNow) {
  FakeTransport inner;
  FaultTransport ft(inner, {Fault(CanFaultKind::kLoss, 0, -1, 1.0)}, 1);
  EXPECT_FALSE(ft.active(CanFaultKind::kLoss));
  ft.Send(Numbered(1));
  EXPECT_EQ(inner.sent.size(), 1u);
}

std::vector<std::uint32_t> LossPattern(std::uint64_t seed) {
  FakeTransport inner;
  FaultTransport ft(inner, {Fault(CanFaultKind::kLoss, 0, -1, 0.3)}, seed);
  ft.SetNow(0);
  for (std::uint32_t i = 0; i < 200; ++i) ft.Send(Numbered(i));
  return Ids(inner.sent);
}

TEST(FaultTransport, SameSeedGivesTheSameLossPatternAnotherSeedAnother) {
  EXPECT_EQ(LossPattern(7), LossPattern(7));
  EXPECT_NE(LossPattern(7), LossPattern(8));
}

TEST(FaultTransport, LossRateIsRoughlyTheRateOverTenThousandFrames) {
  FakeTransport inner;
  FaultTransport ft(inner, {Fault(CanFaultKind::kLoss, 0, -1, 0.1)}, 42);
  ft.SetNow(0);
  int not_sent = 0;
  for (std::uint32_t i = 0; i < 10'000; ++i) not_sent += ft.Send(Numbered(i)) != SendStatus::kSent;
  EXPECT_EQ(not_sent, 0);
  // Deterministic stream: a wide bound (about 3 sigma) that a fixed seed satisfies for good.
  EXPECT_GE(ft.counters().lost, 900u);
  EXPECT_LE(ft.counters().lost, 1100u);
  EXPECT_EQ(ft.counters().lost + inner.sent.size(), 10'000u);
}

TEST(FaultTransport, DelayHoldsFramesUntilDueAndKeepsTheirOrder) {
  FakeTransport inner;
  FaultTransport ft(inner, {Fault(CanFaultKind::kDelay, 0, 10 * kMs, 0.0, 6 * kMs)}, 1);
  ft.SetNow(0);
  EXPECT_EQ(ft.Send(Numbered(1)), SendStatus::kSent);
  EXPECT_EQ(ft.Send(Numbered(2)), SendStatus::kSent);
  ft.SetNow(1 * kMs);
  ft.Send(Numbered(3));
  ft.Flush();
  ft.SetNow(6 * kMs - 1);
  EXPECT_TRUE(inner.sent.empty());
  ft.SetNow(6 * kMs);
  EXPECT_EQ(Ids(inner.sent), (std::vector<std::uint32_t>{1, 2}));
  ft.SetNow(7 * kMs);
  EXPECT_EQ(Ids(inner.sent), (std::vector<std::uint32_t>{1, 2, 3}));
  // Outside the window frames go straight through.
  ft.SetNow(10 * kMs);
  ft.Send(Numbered(4));
  EXPECT_EQ(Ids(inner.sent), (std::vector<std::uint32_t>{1, 2, 3, 4}));
  EXPECT_EQ(ft.counters().delayed, 3u);
  EXPECT_EQ(ft.first_injected_ns(CanFaultKind::kDelay), 0);
}

TEST(FaultTransport, FramesSentAfterTheDelayWindowDoNotOvertakeDelayedOnes) {
  FakeTransport inner;
  FaultTransport ft(inner, {Fault(CanFaultKind::kDelay, 0, 1 * kMs, 0.0, 6 * kMs)}, 1);
  ft.SetNow(0);
  ft.Send(Numbered(1));
  ft.SetNow(1 * kMs);
  ft.Send(Numbered(2));
  ft.Flush();
  EXPECT_TRUE(inner.sent.empty());
  ft.SetNow(6 * kMs);
  EXPECT_EQ(Ids(inner.sent), (std::vector<std::uint32_t>{1, 2}));
  EXPECT_EQ(ft.counters().delayed, 1u);
}

TEST(FaultTransport, ReorderSendsAHeldFrameAfterTheNextOne) {
  FakeTransport inner;
  FaultTransport ft(inner, {Fault(CanFaultKind::kReorder, 0, 1 * kS, 1.0)}, 1);
  ft.SetNow(0);
  for (std::uint32_t i = 1; i <= 5; ++i) EXPECT_EQ(ft.Send(Numbered(i)), SendStatus::kSent);
  ft.Flush();  // 5 stays held while the window lasts
  EXPECT_EQ(Ids(inner.sent), (std::vector<std::uint32_t>{2, 1, 4, 3}));
  ft.SetNow(1 * kS);
  ft.Flush();
  ft.Send(Numbered(6));
  ft.Send(Numbered(7));
  EXPECT_EQ(Ids(inner.sent), (std::vector<std::uint32_t>{2, 1, 4, 3, 5, 6, 7}));
  EXPECT_EQ(ft.counters().reordered, 3u);
}

TEST(FaultTransport, CorruptFlipsExactlyOneDataBitInsideTheWindow) {
  FakeTransport inner;
  FaultTransport ft(inner, {Fault(CanFaultKind::kCorrupt, 0, 1 * kS, 1.0)}, 3);
  ft.SetNow(0);
  const CanFrame three = MakeFrame(0x181, {0xA5, 0x5A, 0xFF});
  for (int i = 0; i < 1000; ++i) ft.Send(three);
  ft.Send(MakeFrame(0x182, {}));  // dlc 0: left alone
  ft.SetNow(1 * kS);
  ft.Send(three);
  ASSERT_EQ(inner.sent.size(), 1002u);
  for (int i = 0; i < 1000; ++i) {
    const CanFrame& got = inner.sent[static_cast<std::size_t>(i)];
    // One bit among the dlc bytes; the bytes past dlc untouched.
    int flipped = 0;
    for (std::size_t b = 0; b < 3; ++b) flipped += std::popcount(static_cast<unsigned>(got.data[b] ^ three.data[b]));
    ASSERT_EQ(flipped, 1) << "frame " << i;
    for (std::size_t b = 3; b < 8; ++b) ASSERT_EQ(got.data[b], 0) << "frame " << i;
  }
  EXPECT_EQ(inner.sent[1000], MakeFrame(0x182, {}));
  EXPECT_EQ(inner.sent[1001], three);
  EXPECT_EQ(ft.counters().corrupted, 1000u);
}

TEST(FaultTransport, BusOffRefusesSendsAndReportsLikeAKernelDriver) {
  VirtualCanBus bus;
  VirtualCanPort& a = bus.AddPort();
  VirtualCanPort& b = bus.AddPort();
  FaultTransport ft(a, {Fault(CanFaultKind::kBusOff, 1 * kMs, 2 * kMs), Fault(CanFaultKind::kBusOff, 5 * kMs, -1)}, 1);
  ft.SetNow(0);
  EXPECT_EQ(ft.Send(Numbered(1)), SendStatus::kSent);
  bus.AdvanceTo(kMs / 2);
  EXPECT_EQ(ReceiveIds(b), (std::vector<std::uint32_t>{1}));

  // Entering: one bus-off error frame, counted once however often SetNow is called.
  ft.SetNow(1 * kMs);
  ft.SetNow(1 * kMs + 10);
  EXPECT_TRUE(ft.active(CanFaultKind::kBusOff));
  EXPECT_EQ(ft.stats().state, BusState::kBusOff);
  EXPECT_EQ(ft.stats().bus_off_events, 1u);
  CanFrame got;
  ASSERT_EQ(ft.Receive(got), ReceiveStatus::kFrame);
  EXPECT_TRUE(got.error);
  EXPECT_EQ(got, MakeBusStateErrorFrame(BusState::kBusOff, false));
  EXPECT_EQ(got.timestamp_ns, 1 * kMs);
  EXPECT_EQ(ft.Receive(got), ReceiveStatus::kEmpty);
  EXPECT_EQ(ft.Send(Numbered(2)), SendStatus::kBusOff);
  ft.Flush();
  bus.AdvanceTo(2 * kMs);
  EXPECT_TRUE(ReceiveIds(b).empty());
  EXPECT_EQ(ft.stats().tx_rejected, 1u);
  EXPECT_EQ(ft.counters().refused_bus_off, 1u);

  // Leaving: a restart frame, back to error-active, sends go through.
  ft.SetNow(3 * kMs);
  ASSERT_EQ(ft.Receive(got), ReceiveStatus::kFrame);
  EXPECT_EQ(got, MakeBusStateErrorFrame(BusState::kErrorActive, true));
  EXPECT_EQ(ft.stats().state, BusState::kErrorActive);
  EXPECT_EQ(ft.stats().restarts, 1u);
  EXPECT_EQ(ft.Send(Numbered(3)), SendStatus::kSent);
  bus.AdvanceTo(4 * kMs);
  EXPECT_EQ(ReceiveIds(b), (std::vector<std::uint32_t>{3}));

  // A second window is a second event; the inner port saw none of it.
  ft.SetNow(5 * kMs);
  EXPECT_EQ(ft.stats().bus_off_events, 2u);
  EXPECT_EQ(ft.stats().error_frames, 3u);
  EXPECT_EQ(a.stats().error_frames, 0u);
  EXPECT_EQ(a.stats().state, BusState::kErrorActive);
  EXPECT_EQ(ft.first_injected_ns(CanFaultKind::kBusOff), 1 * kMs);
}

TEST(FaultTransport, TxFullBacklogFillsThenDrainsInOrderAfterTheWindow) {
  VirtualCanBus bus;
  VirtualCanPort& a = bus.AddPort();
  VirtualCanPort& b = bus.AddPort();
  FaultTransport ft(a, {Fault(CanFaultKind::kTxFull, 0, 10 * kMs)}, 1);
  ft.SetNow(0);
  const auto capacity = static_cast<std::uint32_t>(FaultTransport::kBacklogCapacity);
  for (std::uint32_t i = 0; i < capacity + 6; ++i) {
    EXPECT_EQ(ft.Send(Numbered(i)), i < capacity ? SendStatus::kQueued : SendStatus::kQueueFull) << i;
  }
  ft.Flush();
  bus.AdvanceTo(9 * kMs);
  EXPECT_TRUE(ReceiveIds(b).empty());
  EXPECT_EQ(ft.stats().tx_queued, capacity);
  EXPECT_EQ(ft.stats().tx_rejected, 6u);
  EXPECT_EQ(ft.counters().refused_tx_full, 6u);
  EXPECT_EQ(ft.first_injected_ns(CanFaultKind::kTxFull), 0);

  // After the window: a new frame queues behind the backlog; all arrive in order.
  ft.SetNow(10 * kMs);
  EXPECT_EQ(ft.Send(Numbered(1000)), SendStatus::kQueued);
  std::vector<std::uint32_t> received;
  for (std::int64_t t = 10 * kMs; t <= 30 * kMs; t += kMs) {
    ft.SetNow(t);
    bus.AdvanceTo(t);
    ft.Flush();
    for (const std::uint32_t id : ReceiveIds(b)) received.push_back(id);
  }
  std::vector<std::uint32_t> expected;
  for (std::uint32_t i = 0; i < capacity; ++i) expected.push_back(i);
  expected.push_back(1000);
  EXPECT_EQ(received, expected);
  EXPECT_EQ(ft.Send(Numbered(2000)), SendStatus::kSent);
}

TEST(FaultTransport, BacklogFrameTheInnerTransportRefusesIsRetried) {
  FakeTransport inner;
  FaultTransport ft(inner, {Fault(CanFaultKind::kTxFull, 0, 1 * kMs)}, 1);
  ft.SetNow(0);
  ft.Send(Numbered(1));
  ft.Send(Numbered(2));
  ft.SetNow(1 * kMs);
  inner.refuse = true;
  ft.Flush();
  inner.refuse = false;
  EXPECT_TRUE(inner.sent.empty());
  ft.Flush();
  EXPECT_EQ(Ids(inner.sent), (std::vector<std::uint32_t>{1, 2}));
}

TEST(FaultTransport, RejectsBadFaultsAtConstruction) {
  FakeTransport inner;
  try {
    FaultTransport ft(inner, {Fault(CanFaultKind::kLoss, 0, -1, 1.5)}, 1);
    ADD_FAILURE() << "no exception";
  } catch (const std::invalid_argument& e) {
    EXPECT_STREQ(e.what(), "fault 0 (can_loss): rate 1.5 is not in [0, 1]");
  }
  try {
    FaultTransport ft(inner, {Fault(CanFaultKind::kBusOff, 0, -1), Fault(CanFaultKind::kDelay, 0, -1)}, 1);
    ADD_FAILURE() << "no exception";
  } catch (const std::invalid_argument& e) {
    EXPECT_STREQ(e.what(), "fault 1 (can_delay): delay_ns 0 is not positive");
  }
}

TEST(FaultTransport, ParsesTheCommandLineForm) {
  const std::int64_t origin = 123 * kS;
  EXPECT_EQ(ParseCanFault("can_loss@2+3:0.01", origin), Fault(CanFaultKind::kLoss, origin + 2 * kS, 3 * kS, 0.01));
  EXPECT_EQ(ParseCanFault("can_delay@2+1:6ms", origin),
            Fault(CanFaultKind::kDelay, origin + 2 * kS, 1 * kS, 0.0, 6 * kMs));
  EXPECT_EQ(ParseCanFault("bus_off@5+0.5", origin), Fault(CanFaultKind::kBusOff, origin + 5 * kS, kS / 2));
  EXPECT_EQ(ParseCanFault("tx_full@5+0.2", origin), Fault(CanFaultKind::kTxFull, origin + 5 * kS, 200 * kMs));
  EXPECT_EQ(ParseCanFault("can_reorder@0:0.5", origin), Fault(CanFaultKind::kReorder, origin, -1, 0.5));
  EXPECT_EQ(ParseCanFault("can_corrupt@1.5e+0+2:1", 0), Fault(CanFaultKind::kCorrupt, 1500 * kMs, 2 * kS, 1.0));
  EXPECT_EQ(ParseCanFault("can_delay@0:250us", 0).delay_ns, 250'000);
  EXPECT_EQ(ParseCanFault("can_delay@0:1.5ms", 0).delay_ns, 1'500'000);
}

TEST(FaultTransport, FormatAndParseRoundTrip) {
  const std::int64_t origin = 7 * kS + 3;
  for (const std::string text :
       {"can_loss@2+3:0.01", "can_delay@2+1:6ms", "bus_off@5+0.5", "tx_full@5+0.2", "can_reorder@0:0.5",
        "can_corrupt@0.25+10:1", "can_delay@0+1:250us", "can_delay@1:2s", "can_delay@1:7ns"}) {
    const CanFault fault = ParseCanFault(text, origin);
    EXPECT_EQ(FormatCanFault(fault, origin), text);
    EXPECT_EQ(ParseCanFault(FormatCanFault(fault, origin), origin), fault) << text;
  }
}

TEST(FaultTransport, ParseErrorsNameTheTextTheFieldAndTheFormat) {
  const std::string expected = " (expected KIND@START_S[+DURATION_S][:PARAM])";
  EXPECT_EQ(ParseError("can_loss@x"), "fault \"can_loss@x\": start time \"x\" is not a number" + expected);
  EXPECT_EQ(ParseError("can_los@1:0.1"),
            "fault \"can_los@1:0.1\": unknown kind \"can_los\", known kinds are can_loss, can_delay, can_reorder, "
            "can_corrupt, bus_off, tx_full" +
                expected);
  EXPECT_EQ(ParseError("can_loss"), "fault \"can_loss\": no \"@\" after the kind" + expected);
  EXPECT_EQ(ParseError("can_loss@2+3"), "fault \"can_loss@2+3\": can_loss needs a rate after \":\"" + expected);
  EXPECT_EQ(ParseError("can_loss@2+3:1.5"), "fault \"can_loss@2+3:1.5\": rate \"1.5\" is not in [0, 1]" + expected);
  EXPECT_EQ(ParseError("can_loss@2+y:0.1"), "fault \"can_loss@2+y:0.1\": duration \"y\" is not a number" + expected);
  EXPECT_EQ(ParseError("can_delay@2+1:6"),
            "fault \"can_delay@2+1:6\": delay \"6\" has no unit (ns, us, ms or s)" + expected);
  EXPECT_EQ(ParseError("can_delay@2+1"),
            "fault \"can_delay@2+1\": can_delay needs a delay after \":\" (e.g. 6ms)" + expected);
  EXPECT_EQ(ParseError("bus_off@5+0.5:3"),
            "fault \"bus_off@5+0.5:3\": bus_off takes no parameter, got \":3\"" + expected);
  EXPECT_EQ(ParseError("tx_full@5+0"), "fault \"tx_full@5+0\": duration \"0\" is not positive" + expected);
  EXPECT_EQ(ParseError("tx_full@-1"), "fault \"tx_full@-1\": start time \"-1\" is negative" + expected);
  EXPECT_EQ(ParseError("tx_full@inf"), "fault \"tx_full@inf\": start time \"inf\" is not a number" + expected);
}

TEST(FaultTransport, NoAllocationInSendReceiveFlushAfterConstruction) {
  VirtualCanBus bus;
  VirtualCanPort& a = bus.AddPort();
  VirtualCanPort& b = bus.AddPort();
  FaultTransport ft(
      a,
      {Fault(CanFaultKind::kLoss, 10 * kMs, 20 * kMs, 0.3),
       Fault(CanFaultKind::kDelay, 30 * kMs, 20 * kMs, 0.0, 3 * kMs),
       Fault(CanFaultKind::kReorder, 50 * kMs, 20 * kMs, 0.5), Fault(CanFaultKind::kCorrupt, 70 * kMs, 20 * kMs, 0.5),
       Fault(CanFaultKind::kBusOff, 90 * kMs, 10 * kMs), Fault(CanFaultKind::kTxFull, 110 * kMs, 10 * kMs)},
      5);
  const CanFrame frame = Numbered(0x181);
  std::uint64_t received = 0;
  const foresight::testing::AllocationGuard guard;
  for (std::int64_t t = 0; t < 150 * kMs; t += kMs) {
    ft.SetNow(t);
    bus.AdvanceTo(t);
    CanFrame got;
    while (ft.Receive(got) == ReceiveStatus::kFrame) ++received;
    while (b.Receive(got) == ReceiveStatus::kFrame) ++received;
    for (int i = 0; i < 3; ++i) ft.Send(frame);
    ft.Flush();
  }
  EXPECT_EQ(guard.count(), 0u);
  const FaultCounters& c = ft.counters();
  EXPECT_GT(c.lost, 0u);
  EXPECT_GT(c.delayed, 0u);
  EXPECT_GT(c.reordered, 0u);
  EXPECT_GT(c.corrupted, 0u);
  EXPECT_GT(c.refused_bus_off, 0u);
  EXPECT_GT(ft.stats().tx_queued, 0u);
  EXPECT_GT(received, 300u);
}

}  // namespace
}  // namespace foresight::drivers
