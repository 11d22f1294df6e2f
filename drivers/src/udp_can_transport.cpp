#include "foresight/drivers/udp_can_transport.hpp"

#include <arpa/inet.h>
#include <netinet/in.h>
#include <sys/socket.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>
#include <stdexcept>

namespace foresight::drivers {
namespace {

sockaddr_in Address(const std::string& host, std::uint16_t port, const char* role) {
  sockaddr_in a{};
  a.sin_family = AF_INET;
  a.sin_port = htons(port);
  if (::inet_pton(AF_INET, host.c_str(), &a.sin_addr) != 1) {
    throw std::runtime_error(std::string("CAN over UDP: ") + role + " address '" + host + "' is not an IPv4 address");
  }
  return a;
}

}  // namespace

UdpCanTransport::UdpCanTransport(const UdpCanOptions& options)
    : max_batch_(options.max_frames_per_packet),
      tx_buffer_(kCannelloniHeaderBytes + options.max_frames_per_packet * kCannelloniMaxFrameBytes),
      decoded_(1024),
      rx_(options.rx_capacity) {
  batch_.reserve(options.max_frames_per_packet);
  const sockaddr_in local = Address(options.local_address, options.local_port, "local");
  const sockaddr_in remote = Address(options.remote_address, options.remote_port, "remote");
  const std::string where = options.local_address + ":" + std::to_string(options.local_port);
  fd_ = ::socket(AF_INET, SOCK_DGRAM | SOCK_NONBLOCK | SOCK_CLOEXEC, 0);
  if (fd_ < 0) throw std::runtime_error("CAN over UDP " + where + ": socket: " + std::strerror(errno));
  remote_ = remote;
  if (::bind(fd_, reinterpret_cast<const sockaddr*>(&local), sizeof local) != 0) {
    const int error = errno;
    ::close(fd_);
    throw std::runtime_error("CAN over UDP " + where + ": bind: " + std::strerror(error));
  }
  sockaddr_in bound{};
  socklen_t length = sizeof bound;
  ::getsockname(fd_, reinterpret_cast<sockaddr*>(&bound), &length);
  local_port_ = ntohs(bound.sin_port);
}

UdpCanTransport::~UdpCanTransport() {
  if (fd_ >= 0) ::close(fd_);
}

bool UdpCanTransport::SendBatch() {
  if (batch_.empty()) return true;
  const std::size_t size = EncodeCannelloni(batch_, tx_sequence_, tx_buffer_);
  const ssize_t n =
      ::sendto(fd_, tx_buffer_.data(), size, MSG_DONTWAIT, reinterpret_cast<const sockaddr*>(&remote_), sizeof remote_);
  if (n != static_cast<ssize_t>(size)) {
    stats_.last_errno = n < 0 ? errno : EIO;
    // Pushing back keeps the batch for the next Flush; any other failure loses it (counted).
    if (stats_.last_errno == EAGAIN || stats_.last_errno == ENOBUFS) return false;
    stats_.tx_rejected += batch_.size();
    batch_.clear();
    ++tx_sequence_;
    return true;
  }
  stats_.tx_frames += batch_.size();
  batch_.clear();
  ++tx_sequence_;
  return true;
}

SendStatus UdpCanTransport::Send(const CanFrame& frame) {
  if (batch_.size() == max_batch_ && !SendBatch()) {
    ++stats_.tx_rejected;
    return SendStatus::kQueueFull;
  }
  batch_.push_back(frame);
  if (batch_.size() == max_batch_) SendBatch();
  return batch_.empty() ? SendStatus::kSent : SendStatus::kQueued;
}

void UdpCanTransport::Flush() { SendBatch(); }

ReceiveStatus UdpCanTransport::Receive(CanFrame& frame) {
  // Refill from the next datagram only when the ring is empty.
  while (rx_.empty()) {
    const ssize_t n = ::recv(fd_, rx_buffer_.data(), rx_buffer_.size(), MSG_DONTWAIT);
    if (n < 0) {
      if (errno == EAGAIN || errno == EWOULDBLOCK) return ReceiveStatus::kEmpty;
      stats_.last_errno = errno;
      return ReceiveStatus::kError;
    }
    const std::int64_t now_ns = MonotonicNowNs();
    const CannelloniPacket p = DecodeCannelloni(std::span(rx_buffer_.data(), static_cast<std::size_t>(n)), decoded_);
    if (p.error != CannelloniError::kNone && p.error != CannelloniError::kTooManyFrames) {
      ++stats_.rx_malformed;
      if (p.error == CannelloniError::kTooShort || p.error == CannelloniError::kBadVersion ||
          p.error == CannelloniError::kBadOpcode) {
        continue;
      }
    }
    // Sequence gaps are packets lost on the way.
    if (rx_sequence_known_) stats_.rx_dropped += static_cast<std::uint8_t>(p.sequence - rx_expected_sequence_);
    rx_sequence_known_ = true;
    rx_expected_sequence_ = static_cast<std::uint8_t>(p.sequence + 1);
    stats_.rx_malformed += p.fd_skipped;
    for (std::size_t i = 0; i < p.frame_count; ++i) {
      decoded_[i].timestamp_ns = now_ns;
      if (!rx_.Push(decoded_[i])) ++stats_.rx_dropped;
    }
  }
  rx_.Pop(frame);
  CountReceived(frame, stats_);
  return ReceiveStatus::kFrame;
}

}  // namespace foresight::drivers
