// SocketCAN backend against a real kernel: runs inside the emulated Debian kernel booted by
// tests/kernel/run_kernel_tests.sh (vcan0, and the can0/can1 pair of emulated Kvaser PCI
// controllers on one emulated bus). The host kernel has no CAN, so ctest runs it only there.
#include "foresight/drivers/socketcan_transport.hpp"

#include <gtest/gtest.h>

#include <linux/can.h>
#include <linux/can/error.h>
#include <poll.h>
#include <sys/socket.h>
#include <unistd.h>

#include <chrono>
#include <cstdlib>
#include <cstring>
#include <string>
#include <thread>

namespace foresight::drivers {
namespace {

SocketCanOptions On(const std::string& interface) {
  SocketCanOptions o;
  o.interface = interface;
  return o;
}

// Waits (bounded) for one frame.
ReceiveStatus ReceiveWithin(SocketCanTransport& t, CanFrame& f, int timeout_ms = 2000) {
  pollfd p{t.fd(), POLLIN, 0};
  if (::poll(&p, 1, timeout_ms) != 1) return ReceiveStatus::kEmpty;
  return t.Receive(f);
}

// A raw socket of our own, to send what our backend must cope with (error frames included).
void RawSend(const std::string& interface, canid_t id, std::initializer_list<std::uint8_t> bytes) {
  SocketCanTransport peer(On(interface));
  CanFrame f = MakeFrame(id & CAN_ERR_MASK, bytes);
  f.error = (id & CAN_ERR_FLAG) != 0;
  f.extended = !f.error && f.id > kMaxStandardId;
  ASSERT_EQ(peer.Send(f), SendStatus::kSent);
}

TEST(SocketCan, MissingInterfaceIsAClearError) {
  try {
    SocketCanTransport t(On("nocan7"));
    FAIL() << "expected an error";
  } catch (const std::runtime_error& e) {
    EXPECT_STREQ(e.what(), "SocketCAN 'nocan7': no such interface: No such device");
  }
}

TEST(SocketCan, FramesTravelBetweenSocketsWithMonotonicTimestamps) {
  SocketCanTransport a(On("vcan0"));
  SocketCanTransport b(On("vcan0"));
  CanFrame got;
  EXPECT_EQ(b.Receive(got), ReceiveStatus::kEmpty);  // non-blocking
  const std::int64_t before = MonotonicNowNs();
  const CanFrame sent = MakeFrame(0x123, {0xDE, 0xAD, 0xBE, 0xEF});
  ASSERT_EQ(a.Send(sent), SendStatus::kSent);
  ASSERT_EQ(ReceiveWithin(b, got), ReceiveStatus::kFrame);
  EXPECT_EQ(got, sent);
  EXPECT_GE(got.timestamp_ns, before);
  EXPECT_LE(got.timestamp_ns, MonotonicNowNs());
  // The stamp is the kernel's arrival time, not the read's: a frame read 50 ms late says so.
  ASSERT_EQ(a.Send(sent), SendStatus::kSent);
  std::this_thread::sleep_for(std::chrono::milliseconds(50));
  const std::int64_t read_ns = MonotonicNowNs();
  ASSERT_EQ(ReceiveWithin(b, got), ReceiveStatus::kFrame);
  EXPECT_LT(got.timestamp_ns, read_ns - 40'000'000);
  EXPECT_GT(got.timestamp_ns, read_ns - 1'000'000'000);
  // Extended and remote frames keep their flags.
  CanFrame ext = MakeFrame(0x1ABCDE, {1});
  ASSERT_EQ(a.Send(ext), SendStatus::kSent);
  ASSERT_EQ(ReceiveWithin(b, got), ReceiveStatus::kFrame);
  EXPECT_EQ(got, ext);
  EXPECT_EQ(b.stats().rx_frames, 3u);
  EXPECT_EQ(a.Receive(got), ReceiveStatus::kEmpty);  // own frames are not echoed
}

TEST(SocketCan, FiltersDeliverOnlyMatchingIds) {
  SocketCanOptions o = On("vcan0");
  o.filters = {{0x180, 0x780}};
  SocketCanTransport rx(o);
  SocketCanTransport tx(On("vcan0"));
  tx.Send(MakeFrame(0x201, {1}));
  tx.Send(MakeFrame(0x185, {2}));
  CanFrame got;
  ASSERT_EQ(ReceiveWithin(rx, got), ReceiveStatus::kFrame);
  EXPECT_EQ(got.id, 0x185u);
  EXPECT_EQ(rx.Receive(got), ReceiveStatus::kEmpty);
}

TEST(SocketCan, ErrorFramesReportBusOffAndRestart) {
  SocketCanTransport rx(On("vcan0"));
  SocketCanOptions quiet = On("vcan0");
  quiet.error_mask = 0;
  SocketCanTransport deaf(quiet);
  RawSend("vcan0", CAN_ERR_FLAG | CAN_ERR_BUSOFF, {0, 0, 0, 0, 0, 0, 0, 0});
  CanFrame got;
  ASSERT_EQ(ReceiveWithin(rx, got), ReceiveStatus::kFrame);
  EXPECT_TRUE(got.error);
  // A socket with error mask 0 never sees it.
  EXPECT_EQ(ReceiveWithin(deaf, got, 100), ReceiveStatus::kEmpty);
  EXPECT_EQ(rx.stats().state, BusState::kBusOff);
  EXPECT_EQ(rx.stats().bus_off_events, 1u);
  // While bus-off, sends are refused and reported.
  EXPECT_EQ(rx.Send(MakeFrame(0x1, {})), SendStatus::kBusOff);
  RawSend("vcan0", CAN_ERR_FLAG | CAN_ERR_RESTARTED, {0, 0, 0, 0, 0, 0, 0, 0});
  ASSERT_EQ(ReceiveWithin(rx, got), ReceiveStatus::kFrame);
  EXPECT_EQ(rx.stats().state, BusState::kErrorActive);
  EXPECT_EQ(rx.stats().restarts, 1u);
  EXPECT_EQ(rx.Send(MakeFrame(0x1, {})), SendStatus::kSent);
}

TEST(SocketCan, FullReceiveBufferDropsAreCounted) {
  SocketCanOptions small = On("vcan0");
  small.receive_buffer_bytes = 4096;
  SocketCanTransport rx(small);
  SocketCanTransport tx(On("vcan0"));
  constexpr int kFrames = 400;
  for (int i = 0; i < kFrames; ++i) {
    const SendStatus s = tx.Send(MakeFrame(0x100, {static_cast<std::uint8_t>(i)}));
    ASSERT_TRUE(s == SendStatus::kSent || s == SendStatus::kQueued);
  }
  for (int i = 0; i < 100 && tx.pending_tx() > 0; ++i) tx.Flush();
  ASSERT_EQ(tx.pending_tx(), 0u);
  CanFrame got;
  int received = 0;
  while (ReceiveWithin(rx, got, 200) == ReceiveStatus::kFrame) ++received;
  // The kernel reports drops with the next frame it queues: send one more.
  ASSERT_EQ(tx.Send(MakeFrame(0x100, {0xFF})), SendStatus::kSent);
  ASSERT_EQ(ReceiveWithin(rx, got), ReceiveStatus::kFrame);
  ++received;
  EXPECT_GT(rx.stats().rx_dropped, 0u);
  EXPECT_EQ(static_cast<std::uint64_t>(received) + rx.stats().rx_dropped, static_cast<std::uint64_t>(kFrames + 1));
}

// Interface names the kernel test sets up (environment), or a failure saying so.
std::string Env(const char* name, const char* what) {
  const char* value = std::getenv(name);
  if (value == nullptr) ADD_FAILURE() << "set " << name << " to " << what << " (tests/kernel/run_kernel_tests.sh does)";
  return value == nullptr ? std::string() : std::string(value);
}

// vcan1 behind a token-bucket qdisc (1 Mbit/s, 10 frames deep): the kernel's ENOBUFS path, as a
// real controller's 10-frame TX queue gives it.
TEST(SocketCan, TxQueueFullIsBackPressureAndNothingIsLost) {
  const std::string shaped = Env("FORESIGHT_CAN_SHAPED", "a vcan interface behind a tbf qdisc");
  ASSERT_FALSE(shaped.empty());
  SocketCanOptions big = On(shaped);
  big.receive_buffer_bytes = 1 << 20;
  SocketCanTransport rx(big);
  SocketCanOptions tx_options = On(shaped);
  tx_options.tx_queue_capacity = 512;
  SocketCanTransport tx(tx_options);
  constexpr int kFrames = 300;
  int queued = 0;
  for (int i = 0; i < kFrames; ++i) {
    const SendStatus s =
        tx.Send(MakeFrame(0x200, {static_cast<std::uint8_t>(i & 0xFF), static_cast<std::uint8_t>(i >> 8)}));
    ASSERT_TRUE(s == SendStatus::kSent || s == SendStatus::kQueued) << i;
    queued += s == SendStatus::kQueued ? 1 : 0;
  }
  EXPECT_GT(queued, 0) << "the queue never pushed back";
  EXPECT_EQ(tx.stats().last_errno, ENOBUFS);
  // Flush as the queue drains (never blocking in write), receiving in order meanwhile.
  CanFrame got;
  int received = 0;
  for (int spins = 0; spins < 20000 && received < kFrames; ++spins) {
    tx.Flush();
    while (rx.Receive(got) == ReceiveStatus::kFrame) {
      ASSERT_EQ(got.data[0] | (got.data[1] << 8), received) << "out of order";
      ++received;
    }
    pollfd p{rx.fd(), POLLIN, 0};
    ::poll(&p, 1, 1);
  }
  EXPECT_EQ(received, kFrames);
  EXPECT_EQ(tx.pending_tx(), 0u);
  EXPECT_EQ(tx.stats().tx_frames, static_cast<std::uint64_t>(kFrames));
  EXPECT_EQ(tx.stats().tx_rejected, 0u);
  EXPECT_EQ(rx.stats().rx_dropped, 0u);
}

// Two emulated SJA1000 (Kvaser PCI) controllers on one emulated bus, bitrate set over netlink:
// the real driver path, one frame in flight at a time.
TEST(SocketCan, RealControllerPairDeliversInOrder) {
  const std::string pair = Env("FORESIGHT_CAN_PAIR", "two CAN controllers on one bus, e.g. can0,can1");
  const std::size_t comma = pair.find(',');
  ASSERT_NE(comma, std::string::npos);
  SocketCanTransport tx(On(pair.substr(0, comma)));
  SocketCanTransport rx(On(pair.substr(comma + 1)));
  for (int i = 0; i < 100; ++i) {
    const CanFrame sent = MakeFrame(0x300 + static_cast<std::uint32_t>(i), {static_cast<std::uint8_t>(i), 0xA5});
    ASSERT_EQ(tx.Send(sent), SendStatus::kSent) << i;
    CanFrame got;
    do {
      ASSERT_EQ(ReceiveWithin(rx, got), ReceiveStatus::kFrame) << i;
    } while (got.error);
    ASSERT_EQ(got, sent);
  }
  EXPECT_EQ(rx.stats().rx_frames, 100u);
  EXPECT_EQ(rx.stats().state, BusState::kErrorActive);
}

}  // namespace
}  // namespace foresight::drivers
