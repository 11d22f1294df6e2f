// SocketCAN raw-socket backend (Linux). Non-blocking: a write that meets a full device queue
// (ENOBUFS, EAGAIN) keeps the frame in a fixed-capacity queue, sent in order by later Send or
// Flush calls; a full queue is reported (kQueueFull), never a silent loss or a blocking wait.
// Receives carry the kernel's arrival time of each frame on CLOCK_MONOTONIC (SO_TIMESTAMPNS is
// wall-clock time: converted by the offset between the two clocks at the read);
// frames the kernel dropped for a full socket buffer are counted (SO_RXQ_OVFL); error frames
// (error mask) update the bus state: bus-off and restarts are reported in stats().
//
// The constructor opens and binds the socket and throws std::runtime_error naming the
// interface and the failing call; everything after it is RT-safe. One thread.
#pragma once

#include "foresight/drivers/can_transport.hpp"
#include "foresight/drivers/virtual_can_bus.hpp"

#include <cstdint>
#include <string>
#include <vector>

namespace foresight::drivers {

struct SocketCanOptions {
  std::string interface = "can0";
  std::vector<CanFilter> filters;         // empty: receive everything
  std::uint32_t error_mask = 0x1FFFFFFF;  // CAN_ERR_MASK: all error classes
  std::size_t tx_queue_capacity = 64;     // back-pressure queue behind the kernel's
  int receive_buffer_bytes = 0;           // SO_RCVBUF; 0: the kernel default
  bool receive_own_messages = false;
};

class SocketCanTransport final : public CanTransport {
 public:
  explicit SocketCanTransport(const SocketCanOptions& options);
  ~SocketCanTransport() override;
  SocketCanTransport(const SocketCanTransport&) = delete;
  SocketCanTransport& operator=(const SocketCanTransport&) = delete;

  SendStatus Send(const CanFrame& frame) override;
  ReceiveStatus Receive(CanFrame& frame) override;
  void Flush() override;
  const TransportStats& stats() const override { return stats_; }

  int fd() const { return fd_; }  // for poll(): readable when Receive has a frame
  std::size_t pending_tx() const { return queue_.size(); }

 private:
  enum class WriteResult { kWritten, kBackPressure, kFailed };
  WriteResult Write(const CanFrame& frame);

  int fd_ = -1;
  std::string interface_;
  FrameQueue queue_;
  TransportStats stats_;
  std::uint32_t kernel_drops_ = 0;  // SO_RXQ_OVFL's running total
};

}  // namespace foresight::drivers
