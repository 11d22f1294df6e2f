// systemd's service notification protocol (sd_notify(3)), for `foresight run` as a Type=notify
// service: READY=1 once the cycle runs, WATCHDOG=1 from the supervisor while the cycle makes
// progress, STATUS= lines, STOPPING=1. Without $NOTIFY_SOCKET every call does nothing.
// Supervisor-thread calls (a datagram each); never from the cycle.
#pragma once

#include <cstdint>
#include <string>

namespace foresight::rt {

class ServiceNotifier {
 public:
  // Reads $NOTIFY_SOCKET (a path, or "@name" in the abstract namespace) and $WATCHDOG_USEC
  // (honoured when $WATCHDOG_PID is unset or this process's pid).
  ServiceNotifier();
  ~ServiceNotifier();
  ServiceNotifier(const ServiceNotifier&) = delete;
  ServiceNotifier& operator=(const ServiceNotifier&) = delete;

  bool enabled() const { return fd_ >= 0; }
  // The watchdog interval systemd asked for; 0 when none.
  std::int64_t watchdog_ns() const { return watchdog_ns_; }

  // Sends one state datagram ("READY=1", "WATCHDOG=1", "STATUS=...", "STOPPING=1") without
  // blocking; false when disabled or the send failed (the manager is gone or not reading).
  bool Send(const std::string& state) const;

 private:
  int fd_ = -1;
  std::string address_;
  std::int64_t watchdog_ns_ = 0;
};

}  // namespace foresight::rt
