#include "foresight/drivers/cannelloni.hpp"
#include "foresight/drivers/udp_can_transport.hpp"

#include <arpa/inet.h>
#include <gtest/gtest.h>
#include <poll.h>
#include <sys/socket.h>
#include <unistd.h>

#include <array>
#include <vector>

namespace foresight::drivers {
namespace {

TEST(Cannelloni, EncodesTheDocumentedLayout) {
  const CanFrame frames[] = {MakeFrame(0x123, {0x11, 0x22})};
  std::array<std::uint8_t, 64> out{};
  const std::size_t n = EncodeCannelloni(frames, 7, out);
  const std::vector<std::uint8_t> expected = {2, 0, 7, 0, 1, 0x00, 0x00, 0x01, 0x23, 2, 0x11, 0x22};
  EXPECT_EQ(std::vector<std::uint8_t>(out.begin(), out.begin() + static_cast<std::ptrdiff_t>(n)), expected);
}

TEST(Cannelloni, RoundTripsStandardExtendedRemoteAndErrorFrames) {
  std::vector<CanFrame> frames = {MakeFrame(0x7FF, {1, 2, 3, 4, 5, 6, 7, 8}), MakeFrame(0x1ABCDEF0, {9}),
                                  MakeFrame(0x10, {})};
  CanFrame remote;
  remote.id = 0x321;
  remote.remote = true;
  remote.dlc = 4;
  frames.push_back(remote);
  CanFrame error;
  error.error = true;
  error.id = 0x40;
  error.dlc = 8;
  frames.push_back(error);
  std::array<std::uint8_t, 256> packet{};
  const std::size_t n = EncodeCannelloni(frames, 200, packet);
  ASSERT_EQ(n, CannelloniPacketSize(frames));
  // The extended frame's id carries the EFF flag on the wire.
  EXPECT_EQ(packet[5 + 13], 0x80 | 0x1A);
  std::array<CanFrame, 8> decoded{};
  const CannelloniPacket p = DecodeCannelloni(std::span(packet.data(), n), decoded);
  EXPECT_EQ(p.error, CannelloniError::kNone);
  EXPECT_EQ(p.sequence, 200);
  ASSERT_EQ(p.frame_count, frames.size());
  for (std::size_t i = 0; i < frames.size(); ++i) EXPECT_EQ(decoded[i], frames[i]) << i;
}

TEST(Cannelloni, RejectsMalformedPackets) {
  std::array<CanFrame, 4> out{};
  const std::vector<std::uint8_t> short_packet = {2, 0, 0};
  EXPECT_EQ(DecodeCannelloni(short_packet, out).error, CannelloniError::kTooShort);
  const std::vector<std::uint8_t> v1 = {1, 0, 0, 0, 0};
  EXPECT_EQ(DecodeCannelloni(v1, out).error, CannelloniError::kBadVersion);
  const std::vector<std::uint8_t> ack = {2, 1, 0, 0, 0};
  EXPECT_EQ(DecodeCannelloni(ack, out).error, CannelloniError::kBadOpcode);
  const std::vector<std::uint8_t> truncated = {2, 0, 0, 0, 1, 0, 0, 1, 0x23, 4, 1, 2};
  EXPECT_EQ(DecodeCannelloni(truncated, out).error, CannelloniError::kTruncated);
  const std::vector<std::uint8_t> too_long = {2, 0, 0, 0, 1, 0, 0, 1, 0x23, 9, 1, 2, 3, 4, 5, 6, 7, 8, 9};
  EXPECT_EQ(DecodeCannelloni(too_long, out).error, CannelloniError::kBadLength);
  EXPECT_STREQ(CannelloniErrorName(CannelloniError::kTruncated), "packet ends inside a frame");
}

TEST(Cannelloni, SkipsCanFdFramesAndCountsThem) {
  // One FD frame (length 0x80 | 2, flags byte, 2 data bytes) then a classical one.
  const std::vector<std::uint8_t> packet = {2, 0, 5, 0, 2, 0, 0, 1, 0, 0x82, 0x04, 0xAA, 0xBB, 0, 0, 0, 0x42, 1, 0x99};
  std::array<CanFrame, 4> out{};
  const CannelloniPacket p = DecodeCannelloni(packet, out);
  EXPECT_EQ(p.error, CannelloniError::kNone);
  EXPECT_EQ(p.fd_skipped, 1u);
  ASSERT_EQ(p.frame_count, 1u);
  EXPECT_EQ(out[0], MakeFrame(0x42, {0x99}));
}

bool WaitReadable(int fd) {
  pollfd p{fd, POLLIN, 0};
  return ::poll(&p, 1, 2000) == 1;
}

TEST(UdpCanTransport, BatchesFramesIntoOnePacketOverLoopback) {
  UdpCanOptions rx_options;
  rx_options.remote_port = 9;  // never sends
  UdpCanTransport rx(rx_options);
  UdpCanOptions tx_options;
  tx_options.remote_port = rx.local_port();
  UdpCanTransport tx(tx_options);
  EXPECT_EQ(tx.Send(MakeFrame(0x181, {1, 2})), SendStatus::kQueued);
  EXPECT_EQ(tx.Send(MakeFrame(0x182, {3})), SendStatus::kQueued);
  tx.Flush();
  EXPECT_EQ(tx.stats().tx_frames, 2u);
  ASSERT_TRUE(WaitReadable(rx.fd()));
  CanFrame got;
  ASSERT_EQ(rx.Receive(got), ReceiveStatus::kFrame);
  EXPECT_EQ(got, MakeFrame(0x181, {1, 2}));
  EXPECT_GT(got.timestamp_ns, 0);
  ASSERT_EQ(rx.Receive(got), ReceiveStatus::kFrame);
  EXPECT_EQ(got, MakeFrame(0x182, {3}));
  EXPECT_EQ(rx.Receive(got), ReceiveStatus::kEmpty);
}

// The peer goes away and comes back on the same port (a simulator restarted): sends in between
// are not errors, and the new peer's frames arrive, its restarted sequence counted as a gap.
TEST(UdpCanTransport, SurvivesThePeerRestarting) {
  UdpCanOptions a_options;
  a_options.remote_port = 21980;
  UdpCanTransport a(a_options);
  UdpCanOptions b_options;
  b_options.local_port = 21980;
  b_options.remote_port = a.local_port();
  CanFrame got;
  for (int life = 0; life < 2; ++life) {
    UdpCanTransport b(b_options);
    for (int i = 0; i < 3; ++i) {
      b.Send(MakeFrame(0x181, {static_cast<std::uint8_t>(i)}));
      b.Flush();
    }
    for (int i = 0; i < 3; ++i) {
      ASSERT_TRUE(WaitReadable(a.fd())) << "life " << life;
      ASSERT_EQ(a.Receive(got), ReceiveStatus::kFrame);
      EXPECT_EQ(got, MakeFrame(0x181, {static_cast<std::uint8_t>(i)}));
    }
    a.Send(MakeFrame(0x201, {1}));
    a.Flush();
    ASSERT_TRUE(WaitReadable(b.fd()));
    ASSERT_EQ(b.Receive(got), ReceiveStatus::kFrame);
  }
  // With the peer gone, sending still works (nobody listens: UDP drops it).
  a.Send(MakeFrame(0x201, {2}));
  a.Flush();
  EXPECT_EQ(a.stats().tx_rejected, 0u);
  EXPECT_EQ(a.stats().rx_frames, 6u);
  EXPECT_GE(a.stats().rx_dropped, 1u);  // the second peer's sequence started again
}

TEST(UdpCanTransport, CountsMalformedPacketsAndSequenceGaps) {
  UdpCanOptions options;
  options.remote_port = 9;
  UdpCanTransport rx(options);
  const int raw = ::socket(AF_INET, SOCK_DGRAM, 0);
  ASSERT_GE(raw, 0);
  sockaddr_in to{};
  to.sin_family = AF_INET;
  to.sin_port = htons(rx.local_port());
  ::inet_pton(AF_INET, "127.0.0.1", &to.sin_addr);
  auto send = [&](const std::vector<std::uint8_t>& bytes) {
    ::sendto(raw, bytes.data(), bytes.size(), 0, reinterpret_cast<const sockaddr*>(&to), sizeof to);
  };
  send({9, 9, 9});                           // garbage
  send({2, 0, 10, 0, 1, 0, 0, 0, 0x11, 0});  // sequence 10
  send({2, 0, 13, 0, 1, 0, 0, 0, 0x12, 0});  // sequence 13: 11 and 12 lost
  ::close(raw);
  CanFrame got;
  int frames = 0;
  for (int tries = 0; tries < 3 && frames < 2; ++tries) {
    ASSERT_TRUE(WaitReadable(rx.fd()));
    while (rx.Receive(got) == ReceiveStatus::kFrame) ++frames;
  }
  EXPECT_EQ(frames, 2);
  EXPECT_EQ(rx.stats().rx_malformed, 1u);
  EXPECT_EQ(rx.stats().rx_dropped, 2u);
}

TEST(UdpCanTransport, BadAddressIsAClearError) {
  UdpCanOptions options;
  options.remote_address = "not-an-ip";
  try {
    UdpCanTransport t(options);
    FAIL() << "expected an error";
  } catch (const std::runtime_error& e) {
    EXPECT_STREQ(e.what(), "CAN over UDP: remote address 'not-an-ip' is not an IPv4 address");
  }
}

}  // namespace
}  // namespace foresight::drivers
