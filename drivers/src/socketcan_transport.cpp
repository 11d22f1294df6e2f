#include "foresight/drivers/socketcan_transport.hpp"

#include <linux/can.h>
#include <linux/can/raw.h>
#include <net/if.h>
#include <sys/socket.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>
#include <ctime>
#include <stdexcept>

namespace foresight::drivers {
namespace {

[[noreturn]] void Throw(const std::string& interface, const char* what, int error) {
  throw std::runtime_error("SocketCAN '" + interface + "': " + what + ": " + std::strerror(error));
}

can_frame ToKernel(const CanFrame& f) {
  can_frame k{};
  k.can_id = f.id & (f.extended ? CAN_EFF_MASK : CAN_SFF_MASK);
  if (f.extended) k.can_id |= CAN_EFF_FLAG;
  if (f.remote) k.can_id |= CAN_RTR_FLAG;
  if (f.error) k.can_id = (f.id & CAN_ERR_MASK) | CAN_ERR_FLAG;
  k.len = f.dlc > 8 ? 8 : f.dlc;
  std::memcpy(k.data, f.data.data(), 8);
  return k;
}

CanFrame FromKernel(const can_frame& k) {
  CanFrame f;
  f.error = (k.can_id & CAN_ERR_FLAG) != 0;
  f.extended = !f.error && (k.can_id & CAN_EFF_FLAG) != 0;
  f.remote = !f.error && (k.can_id & CAN_RTR_FLAG) != 0;
  f.id = f.error ? (k.can_id & CAN_ERR_MASK) : (k.can_id & (f.extended ? CAN_EFF_MASK : CAN_SFF_MASK));
  f.dlc = k.len > 8 ? 8 : k.len;
  std::memcpy(f.data.data(), k.data, 8);
  return f;
}

}  // namespace

SocketCanTransport::SocketCanTransport(const SocketCanOptions& options)
    : interface_(options.interface), queue_(options.tx_queue_capacity) {
  if (options.interface.empty() || options.interface.size() >= IFNAMSIZ) {
    throw std::runtime_error("SocketCAN '" + options.interface + "': interface name must be 1.." +
                             std::to_string(IFNAMSIZ - 1) + " characters");
  }
  fd_ = ::socket(PF_CAN, SOCK_RAW | SOCK_NONBLOCK | SOCK_CLOEXEC, CAN_RAW);
  if (fd_ < 0)
    Throw(interface_, "socket(PF_CAN, SOCK_RAW, CAN_RAW) failed (is the can and can-raw kernel support loaded?)",
          errno);
  try {
    // Filters, error mask, own-message echo, drop counting, buffer size; then bind.
    if (!options.filters.empty()) {
      std::vector<can_filter> filters;
      for (const CanFilter& f : options.filters) filters.push_back(can_filter{f.id, f.mask});
      if (::setsockopt(fd_, SOL_CAN_RAW, CAN_RAW_FILTER, filters.data(),
                       static_cast<socklen_t>(filters.size() * sizeof(can_filter))) != 0) {
        Throw(interface_, "setsockopt(CAN_RAW_FILTER)", errno);
      }
    }
    can_err_mask_t mask = options.error_mask & CAN_ERR_MASK;
    if (::setsockopt(fd_, SOL_CAN_RAW, CAN_RAW_ERR_FILTER, &mask, sizeof mask) != 0) {
      Throw(interface_, "setsockopt(CAN_RAW_ERR_FILTER)", errno);
    }
    const int own = options.receive_own_messages ? 1 : 0;
    if (::setsockopt(fd_, SOL_CAN_RAW, CAN_RAW_RECV_OWN_MSGS, &own, sizeof own) != 0) {
      Throw(interface_, "setsockopt(CAN_RAW_RECV_OWN_MSGS)", errno);
    }
    const int one = 1;
    if (::setsockopt(fd_, SOL_SOCKET, SO_RXQ_OVFL, &one, sizeof one) != 0)
      Throw(interface_, "setsockopt(SO_RXQ_OVFL)", errno);
    // The kernel's receive time of each frame (in CLOCK_REALTIME; Receive converts it).
    if (::setsockopt(fd_, SOL_SOCKET, SO_TIMESTAMPNS, &one, sizeof one) != 0)
      Throw(interface_, "setsockopt(SO_TIMESTAMPNS)", errno);
    if (options.receive_buffer_bytes > 0 && ::setsockopt(fd_, SOL_SOCKET, SO_RCVBUF, &options.receive_buffer_bytes,
                                                         sizeof options.receive_buffer_bytes) != 0) {
      Throw(interface_, "setsockopt(SO_RCVBUF)", errno);
    }
    const unsigned index = ::if_nametoindex(options.interface.c_str());
    if (index == 0) Throw(interface_, "no such interface", errno);
    sockaddr_can addr{};
    addr.can_family = AF_CAN;
    addr.can_ifindex = static_cast<int>(index);
    if (::bind(fd_, reinterpret_cast<sockaddr*>(&addr), sizeof addr) != 0) Throw(interface_, "bind", errno);
  } catch (...) {
    ::close(fd_);
    throw;
  }
}

SocketCanTransport::~SocketCanTransport() {
  if (fd_ >= 0) ::close(fd_);
}

SocketCanTransport::WriteResult SocketCanTransport::Write(const CanFrame& frame) {
  const can_frame k = ToKernel(frame);
  const ssize_t n = ::send(fd_, &k, sizeof k, MSG_DONTWAIT);
  if (n == static_cast<ssize_t>(sizeof k)) {
    ++stats_.tx_frames;
    return WriteResult::kWritten;
  }
  stats_.last_errno = n < 0 ? errno : EIO;
  // A full device queue is back-pressure, not an error (a real controller queues 10 frames).
  if (stats_.last_errno == ENOBUFS || stats_.last_errno == EAGAIN) return WriteResult::kBackPressure;
  return WriteResult::kFailed;
}

SendStatus SocketCanTransport::Send(const CanFrame& frame) {
  if (stats_.state == BusState::kBusOff) {
    ++stats_.tx_rejected;
    return SendStatus::kBusOff;
  }
  // In order: only when nothing waits may a frame go straight to the kernel.
  Flush();
  if (queue_.empty()) {
    const WriteResult r = Write(frame);
    if (r == WriteResult::kWritten) return SendStatus::kSent;
    if (r == WriteResult::kFailed) {
      ++stats_.tx_rejected;
      return stats_.last_errno == ENETDOWN ? SendStatus::kBusOff : SendStatus::kError;
    }
  }
  if (queue_.Push(frame)) {
    ++stats_.tx_queued;
    return SendStatus::kQueued;
  }
  ++stats_.tx_rejected;
  return SendStatus::kQueueFull;
}

void SocketCanTransport::Flush() {
  while (!queue_.empty()) {
    const WriteResult r = Write(queue_.Front());
    if (r == WriteResult::kBackPressure) return;
    CanFrame done;
    queue_.Pop(done);
    if (r == WriteResult::kFailed) ++stats_.tx_rejected;
  }
}

ReceiveStatus SocketCanTransport::Receive(CanFrame& frame) {
  can_frame k{};
  iovec iov{&k, sizeof k};
  alignas(cmsghdr) char control[CMSG_SPACE(sizeof(std::uint32_t)) + CMSG_SPACE(sizeof(timespec))];
  msghdr msg{};
  msg.msg_iov = &iov;
  msg.msg_iovlen = 1;
  msg.msg_control = control;
  msg.msg_controllen = sizeof control;
  const ssize_t n = ::recvmsg(fd_, &msg, MSG_DONTWAIT);
  if (n < 0) {
    if (errno == EAGAIN || errno == EWOULDBLOCK) return ReceiveStatus::kEmpty;
    stats_.last_errno = errno;
    return ReceiveStatus::kError;
  }
  const std::int64_t now_ns = MonotonicNowNs();
  std::int64_t received_ns = now_ns;
  for (cmsghdr* c = CMSG_FIRSTHDR(&msg); c != nullptr; c = CMSG_NXTHDR(&msg, c)) {
    // SCM_TIMESTAMPNS: when the kernel took the frame, on CLOCK_REALTIME; moved to CLOCK_MONOTONIC
    // by the two clocks' offset now (a wall-clock step between arrival and this read shows as
    // the step; the read time is kept if the result would be in the future).
    if (c->cmsg_level == SOL_SOCKET && c->cmsg_type == SCM_TIMESTAMPNS) {
      timespec arrival{}, realtime{};
      std::memcpy(&arrival, CMSG_DATA(c), sizeof arrival);
      clock_gettime(CLOCK_REALTIME, &realtime);
      const std::int64_t age_ns = (static_cast<std::int64_t>(realtime.tv_sec) - arrival.tv_sec) * 1'000'000'000 +
                                  (realtime.tv_nsec - arrival.tv_nsec);
      if (age_ns >= 0) received_ns = now_ns - age_ns;
    }
    // SO_RXQ_OVFL: the kernel's running count of frames dropped on this socket.
    if (c->cmsg_level == SOL_SOCKET && c->cmsg_type == SO_RXQ_OVFL) {
      std::uint32_t total = 0;
      std::memcpy(&total, CMSG_DATA(c), sizeof total);
      stats_.rx_dropped += total - kernel_drops_;
      kernel_drops_ = total;
    }
  }
  if (n != static_cast<ssize_t>(sizeof k)) {
    ++stats_.rx_malformed;
    return ReceiveStatus::kEmpty;
  }
  frame = FromKernel(k);
  frame.timestamp_ns = received_ns;
  CountReceived(frame, stats_);
  return ReceiveStatus::kFrame;
}

}  // namespace foresight::drivers
