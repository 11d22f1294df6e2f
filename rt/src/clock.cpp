#include "foresight/rt/clock.hpp"

#include <cerrno>
#include <ctime>
#include <thread>

namespace foresight::rt {

TimePoint WallClock::Now() const { return std::chrono::steady_clock::now(); }

TimePoint WallClock::SleepUntil(TimePoint deadline) {
  const std::int64_t ns = deadline.time_since_epoch().count();
  timespec t{};
  t.tv_sec = static_cast<time_t>(ns / 1'000'000'000);
  t.tv_nsec = static_cast<long>(ns % 1'000'000'000);
  // EINTR (a signal) restarts the same absolute sleep; nothing else can fail for a valid time.
  while (clock_nanosleep(CLOCK_MONOTONIC, TIMER_ABSTIME, &t, nullptr) == EINTR) {
  }
  return Now();
}

TimePoint VirtualClock::SleepUntil(TimePoint deadline) {
  while (held_.load(std::memory_order_acquire)) std::this_thread::yield();
  std::int64_t now = now_ns_.load(std::memory_order_relaxed);
  const std::int64_t target = deadline.time_since_epoch().count();
  while (now < target && !now_ns_.compare_exchange_weak(now, target, std::memory_order_acq_rel)) {
  }
  return Now();
}

void VirtualClock::Advance(Nanoseconds step) {
  if (step.count() > 0) now_ns_.fetch_add(step.count(), std::memory_order_acq_rel);
}

}  // namespace foresight::rt
