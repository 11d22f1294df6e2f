#include "foresight/rt/service_supervisor.hpp"

#include <chrono>

namespace foresight::rt {

ServiceSupervisor::ServiceSupervisor(const ServiceNotifier& notifier, std::function<std::int64_t()> cycles)
    : notifier_(notifier), cycles_(std::move(cycles)) {}

ServiceSupervisor::~ServiceSupervisor() { Stop(); }

void ServiceSupervisor::Start() {
  if (!notifier_.enabled() || thread_.joinable()) return;
  const std::int64_t watchdog_ns = notifier_.watchdog_ns();
  const auto period = std::chrono::nanoseconds(watchdog_ns > 0 ? watchdog_ns / 2 : 100'000'000);
  thread_ = std::thread([this, period] {
    std::unique_lock<std::mutex> lock(mutex_);
    while (!wake_.wait_for(lock, period, [this] { return stop_; })) {
      lock.unlock();
      Tick();
      lock.lock();
    }
  });
}

void ServiceSupervisor::Stop() {
  if (!thread_.joinable()) return;
  {
    const std::lock_guard<std::mutex> lock(mutex_);
    stop_ = true;
  }
  wake_.notify_all();
  thread_.join();
  notifier_.Send("STOPPING=1");
}

void ServiceSupervisor::Tick() {
  const std::int64_t now = cycles_();
  // Ready once the cycle has run; the watchdog is petted only for progress since the last look.
  if (!ready_ && now > 0) {
    ready_.store(notifier_.Send("READY=1\nSTATUS=cycle running"));
  } else if (ready_ && now > last_cycles_ && notifier_.watchdog_ns() > 0) {
    if (notifier_.Send("WATCHDOG=1")) ++pets_;
  }
  last_cycles_ = now;
}

}  // namespace foresight::rt
