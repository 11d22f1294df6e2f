// CAN over UDP in the cannelloni format: reaches a bus on another host through the cannelloni
// tool, or the simulator over loopback. Send batches frames into one packet, sent by Flush (or
// when the batch is full); a socket that pushes back keeps the packet for the next Flush.
// Receive decodes whole packets into a ring; each packet missing from the sequence numbers counts
// once in rx_dropped,
// undecodable packets as malformed. Timestamps are CLOCK_MONOTONIC at read.
//
// The constructor binds and throws std::runtime_error naming the address and the failing call;
// everything after it is RT-safe. One thread.
#pragma once

#include "foresight/drivers/can_transport.hpp"
#include "foresight/drivers/cannelloni.hpp"

#include <netinet/in.h>

#include <array>
#include <cstdint>
#include <string>
#include <vector>

namespace foresight::drivers {

struct UdpCanOptions {
  std::string local_address = "127.0.0.1";
  std::uint16_t local_port = 0;  // 0: any free port (see local_port())
  std::string remote_address = "127.0.0.1";
  std::uint16_t remote_port = 20000;       // where every packet goes; packets from anyone are read
  std::size_t max_frames_per_packet = 32;  // a batch this full is sent at once
  std::size_t rx_capacity = 256;
};

class UdpCanTransport final : public CanTransport {
 public:
  explicit UdpCanTransport(const UdpCanOptions& options);
  ~UdpCanTransport() override;
  UdpCanTransport(const UdpCanTransport&) = delete;
  UdpCanTransport& operator=(const UdpCanTransport&) = delete;

  SendStatus Send(const CanFrame& frame) override;
  ReceiveStatus Receive(CanFrame& frame) override;
  void Flush() override;
  const TransportStats& stats() const override { return stats_; }

  std::uint16_t local_port() const { return local_port_; }
  int fd() const { return fd_; }

 private:
  bool SendBatch();

  int fd_ = -1;
  std::uint16_t local_port_ = 0;
  sockaddr_in remote_{};
  std::vector<CanFrame> batch_;  // capacity fixed at construction
  std::size_t max_batch_;
  std::vector<std::uint8_t> tx_buffer_;
  std::array<std::uint8_t, 65536> rx_buffer_{};
  std::vector<CanFrame> decoded_;  // one packet's frames
  FrameQueue rx_;
  TransportStats stats_;
  std::uint8_t tx_sequence_ = 0;
  std::uint8_t rx_expected_sequence_ = 0;
  bool rx_sequence_known_ = false;
};

}  // namespace foresight::drivers
