// The fixed-rate cycle (cactus-rt's cyclic thread, ros2_control's read -> update -> write): one
// thread that calls a task once per period at absolute deadlines on a Clock, with the real-time
// settings applied to itself. Overrun policy: when a cycle's work ends past the next deadline, the
// missed periods are skipped, not caught up; overrunning cycles, skipped periods and the longest
// run of consecutive overruns are counted. After Start() the loop itself allocates, locks, logs
// and throws nothing; the task must do the same.
#pragma once

#include "foresight/rt/clock.hpp"
#include "foresight/rt/realtime.hpp"

#include <atomic>
#include <cstdint>
#include <thread>

namespace foresight::rt {

struct CycleConfig {
  Nanoseconds period{4'000'000};  // the drives' 250 Hz
  // Where the deadlines fall: at multiples of the period on the clock plus this (0 to period - 1),
  // the first one at least a period after Start; negative: one period after Start, wherever that
  // is. (With a period that is a multiple of the kernel's tick, this is the phase to the tick.)
  Nanoseconds phase{-1};
  RealtimeOptions realtime{};
};

// What one cycle is told.
struct CycleTiming {
  std::int64_t index = 0;  // period number since start: skipped periods are not numbered again
  TimePoint scheduled{};   // this period's deadline
  TimePoint woke{};        // when the sleep returned (woke - scheduled: wake-up latency)
};

// Called on the cycle thread once per period. Must not allocate, lock, log or throw.
class CycleTask {
 public:
  virtual ~CycleTask() = default;
  virtual void Cycle(const CycleTiming& timing) = 0;
};

struct CycleStats {
  std::int64_t cycles = 0;
  std::int64_t overruns = 0;         // cycles whose work ended past the next deadline
  std::int64_t skipped_periods = 0;  // deadlines dropped by the overrun policy
  std::int64_t longest_overrun_run = 0;
  std::int64_t max_wake_latency_ns = 0;
  std::int64_t max_compute_ns = 0;  // task's work per cycle, on the clock
};

class CycleThread {
 public:
  // The clock must outlive the thread. Throws std::invalid_argument for a non-positive period, a
  // phase of a period or more, or bad real-time options.
  CycleThread(Clock& clock, const CycleConfig& config);
  ~CycleThread();  // stops
  CycleThread(const CycleThread&) = delete;
  CycleThread& operator=(const CycleThread&) = delete;

  // Starts the thread; returns once it has applied its real-time settings, with what was granted
  // (print the warnings once). The task must outlive Stop(). Throws std::logic_error if running.
  RealtimeReport Start(CycleTask& task);
  // Asks the loop to finish its current cycle and joins it. Safe to call twice.
  void Stop();
  // Asks without joining: a loop asleep on a held VirtualClock then runs no further cycle once
  // the clock is released (lockstep: the episode ends at a fixed cycle). Stop() afterwards.
  void RequestStop() { stop_.store(true, std::memory_order_relaxed); }
  bool running() const { return thread_.joinable(); }

  // A consistent-enough snapshot from any thread (each counter is read atomically).
  CycleStats stats() const;

 private:
  void Loop(CycleTask& task);

  Clock& clock_;
  CycleConfig config_;
  std::thread thread_;
  std::atomic<bool> stop_{false};
  std::atomic<std::int64_t> cycles_{0}, overruns_{0}, skipped_{0}, longest_run_{0}, max_wake_ns_{0}, max_compute_ns_{0};
};

}  // namespace foresight::rt
