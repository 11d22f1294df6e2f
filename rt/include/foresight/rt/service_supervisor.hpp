// The service's supervisor: a thread beside the controller (never the cycle) that tells systemd
// READY=1 once the cycle runs and pets its watchdog only while the cycle makes progress, so that a
// stuck cycle is noticed and the unit restarted (after which the arm holds for an operator's go).
#pragma once

#include "foresight/rt/service_notify.hpp"

#include <atomic>
#include <condition_variable>
#include <functional>
#include <mutex>
#include <thread>

namespace foresight::rt {

class ServiceSupervisor {
 public:
  // `cycles` reads the cycle thread's cycle count (any thread). Ticks every half watchdog
  // interval (every 100 ms without a watchdog, to tell READY=1 promptly).
  ServiceSupervisor(const ServiceNotifier& notifier, std::function<std::int64_t()> cycles);
  ~ServiceSupervisor();  // Stop()
  ServiceSupervisor(const ServiceSupervisor&) = delete;
  ServiceSupervisor& operator=(const ServiceSupervisor&) = delete;

  // Starts the ticking thread; nothing happens when the notifier is disabled.
  void Start();
  // Joins the thread and tells STOPPING=1.
  void Stop();

  // One look (the thread's step; public so tests step it by hand): READY=1 on the first count
  // above 0, then WATCHDOG=1 when the count moved since the last look.
  void Tick();
  bool ready() const { return ready_.load(); }
  std::int64_t pets() const { return pets_.load(); }

 private:
  const ServiceNotifier& notifier_;
  std::function<std::int64_t()> cycles_;
  std::int64_t last_cycles_ = 0;
  std::atomic<std::int64_t> pets_{0};
  std::atomic<bool> ready_{false};
  std::mutex mutex_;
  std::condition_variable wake_;
  bool stop_ = false;
  std::thread thread_;
};

}  // namespace foresight::rt
