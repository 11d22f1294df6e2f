#include "foresight/rt/cycle_thread.hpp"

#include <future>
#include <stdexcept>

namespace foresight::rt {
namespace {

void StoreMax(std::atomic<std::int64_t>& target, std::int64_t value) {
  std::int64_t seen = target.load(std::memory_order_relaxed);
  while (value > seen && !target.compare_exchange_weak(seen, value, std::memory_order_relaxed)) {
  }
}

}  // namespace

CycleThread::CycleThread(Clock& clock, const CycleConfig& config) : clock_(clock), config_(config) {
  if (config_.period.count() <= 0) {
    throw std::invalid_argument("cycle: period must be positive, got " + std::to_string(config_.period.count()) +
                                " ns");
  }
  if (config_.phase >= config_.period) {
    throw std::invalid_argument("cycle: phase must be below the period (" + std::to_string(config_.period.count()) +
                                " ns), got " + std::to_string(config_.phase.count()) + " ns");
  }
  ValidateRealtimeOptions(config_.realtime);
}

CycleThread::~CycleThread() { Stop(); }

RealtimeReport CycleThread::Start(CycleTask& task) {
  if (thread_.joinable()) throw std::logic_error("cycle: already running");
  stop_.store(false, std::memory_order_relaxed);
  std::promise<RealtimeReport> applied;
  std::future<RealtimeReport> report = applied.get_future();
  // The thread owns the promise, so nothing it touches dies with this frame.
  thread_ = std::thread([this, &task, applied = std::move(applied)]() mutable {
    applied.set_value(ApplyToThisThread(config_.realtime));
    Loop(task);
  });
  return report.get();
}

void CycleThread::Stop() {
  stop_.store(true, std::memory_order_relaxed);
  if (thread_.joinable()) thread_.join();
}

void CycleThread::Loop(CycleTask& task) {
  const Nanoseconds period = config_.period;
  TimePoint next = clock_.Now() + period;
  if (config_.phase.count() >= 0) {
    // Forward to the next deadline at the asked phase.
    const Nanoseconds ahead = (config_.phase - next.time_since_epoch() % period + period) % period;
    next += ahead;
  }
  std::int64_t index = 0, run = 0;
  while (!stop_.load(std::memory_order_relaxed)) {
    const TimePoint woke = clock_.SleepUntil(next);
    if (stop_.load(std::memory_order_relaxed)) break;
    task.Cycle({index, next, woke});
    const TimePoint done = clock_.Now();
    StoreMax(max_wake_ns_, (woke - next).count());
    StoreMax(max_compute_ns_, (done - woke).count());
    cycles_.fetch_add(1, std::memory_order_relaxed);
    // Past the next deadline: skip every period already missed rather than catch up.
    next += period;
    ++index;
    if (done >= next) {
      const std::int64_t missed = (done - next) / period + 1;
      next += missed * period;
      index += missed;
      overruns_.fetch_add(1, std::memory_order_relaxed);
      skipped_.fetch_add(missed, std::memory_order_relaxed);
      StoreMax(longest_run_, ++run);
    } else {
      run = 0;
    }
  }
}

CycleStats CycleThread::stats() const {
  CycleStats s;
  s.cycles = cycles_.load(std::memory_order_relaxed);
  s.overruns = overruns_.load(std::memory_order_relaxed);
  s.skipped_periods = skipped_.load(std::memory_order_relaxed);
  s.longest_overrun_run = longest_run_.load(std::memory_order_relaxed);
  s.max_wake_latency_ns = max_wake_ns_.load(std::memory_order_relaxed);
  s.max_compute_ns = max_compute_ns_.load(std::memory_order_relaxed);
  return s;
}

}  // namespace foresight::rt
