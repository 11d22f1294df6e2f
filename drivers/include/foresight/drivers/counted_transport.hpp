// A CAN transport that knows how many frames have arrived: Pump reads everything the inner
// transport has waiting into a ring without handing any frame out, and AwaitArrived waits (poll
// on the inner transport's descriptor) until a given number of data frames has come. A lockstep
// link uses it to make sure every frame its peer sent for a period is in before the period ends,
// on any transport with a descriptor (CAN over UDP, SocketCAN). Error frames are handed out but
// not counted: they are the local controller's, not the peer's.
//
// Construction allocates the ring; everything after it is allocation-free. One thread.
#pragma once

#include "foresight/drivers/can_transport.hpp"

#include <cstdint>

namespace foresight::drivers {

class CountedTransport final : public CanTransport {
 public:
  // `inner` must outlive this object; `fd` is its descriptor (readable when it has a frame).
  CountedTransport(CanTransport& inner, int fd, std::size_t capacity = 1024);

  SendStatus Send(const CanFrame& frame) override { return inner_.Send(frame); }
  ReceiveStatus Receive(CanFrame& frame) override;
  void Flush() override { inner_.Flush(); }
  // The inner transport's, with frames the ring had no room for added to rx_dropped.
  const TransportStats& stats() const override;

  // Reads every waiting frame into the ring. Returns false when a read failed.
  bool Pump();
  // Waits until at least `total` data frames have arrived in all, or until CLOCK_MONOTONIC
  // reaches `deadline_ns`; true when they have.
  bool AwaitArrived(std::uint64_t total, std::int64_t deadline_ns);
  std::uint64_t frames_arrived() const { return arrived_; }
  std::uint64_t frames_sent() const { return inner_.stats().tx_frames; }

 private:
  CanTransport& inner_;
  int fd_;
  FrameQueue ring_;
  std::uint64_t arrived_ = 0, overflow_ = 0;
  mutable TransportStats stats_;
};

}  // namespace foresight::drivers
