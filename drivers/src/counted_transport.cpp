#include "foresight/drivers/counted_transport.hpp"

#include <poll.h>

namespace foresight::drivers {

CountedTransport::CountedTransport(CanTransport& inner, int fd, std::size_t capacity)
    : inner_(inner), fd_(fd), ring_(capacity) {}

bool CountedTransport::Pump() {
  CanFrame f;
  for (;;) {
    const ReceiveStatus s = inner_.Receive(f);
    if (s == ReceiveStatus::kEmpty) return true;
    if (s == ReceiveStatus::kError) return false;
    if (!f.error) ++arrived_;
    if (!ring_.Push(f)) ++overflow_;
  }
}

ReceiveStatus CountedTransport::Receive(CanFrame& frame) {
  if (ring_.Pop(frame)) return ReceiveStatus::kFrame;
  const ReceiveStatus s = inner_.Receive(frame);
  if (s == ReceiveStatus::kFrame && !frame.error) ++arrived_;
  return s;
}

bool CountedTransport::AwaitArrived(std::uint64_t total, std::int64_t deadline_ns) {
  for (;;) {
    Pump();
    if (arrived_ >= total) return true;
    const std::int64_t left_ns = deadline_ns - MonotonicNowNs();
    if (left_ns <= 0) return false;
    pollfd p{fd_, POLLIN, 0};
    ::poll(&p, 1, static_cast<int>(left_ns / 1'000'000) + 1);
  }
}

const TransportStats& CountedTransport::stats() const {
  stats_ = inner_.stats();
  stats_.rx_dropped += overflow_;
  return stats_;
}

}  // namespace foresight::drivers
