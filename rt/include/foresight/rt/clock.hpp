// The controller's time. Every rt component reads time and sleeps through a Clock, so the same
// cycle code runs on the robot (WallClock: CLOCK_MONOTONIC, absolute-deadline sleeps) and in
// lockstep simulation and tests (VirtualClock: time moves only when told, deterministic and
// faster than real time). Time points are std::chrono::steady_clock's (CLOCK_MONOTONIC on Linux).
#pragma once

#include <atomic>
#include <chrono>

namespace foresight::rt {

using TimePoint = std::chrono::steady_clock::time_point;
using Nanoseconds = std::chrono::nanoseconds;

class Clock {
 public:
  virtual ~Clock() = default;
  // Thread-safe, allocation-free.
  virtual TimePoint Now() const = 0;
  // Returns at `deadline` or later (never earlier) with the time it returned at. Wall clock: an
  // absolute clock_nanosleep, so a preemption before the call does not make it late. Called by
  // one thread at a time.
  virtual TimePoint SleepUntil(TimePoint deadline) = 0;
};

class WallClock final : public Clock {
 public:
  TimePoint Now() const override;
  TimePoint SleepUntil(TimePoint deadline) override;
};

// Starts at `start` and moves only forward: SleepUntil jumps to its deadline, Advance by a step.
// While held, SleepUntil waits until released. Lockstep protocol: only the cycle thread holds,
// and only at the end of a cycle, its plant's work included (ControlCycle after a state change
// the mission waits for, a simulated plant when an observation is due); only the mission releases
// (once it has queued what it decided); so every exchange between them happens at a virtual time
// fixed by the episode, never by thread timing.
class VirtualClock final : public Clock {
 public:
  explicit VirtualClock(TimePoint start = TimePoint(std::chrono::seconds(1)))
      : now_ns_(start.time_since_epoch().count()) {}
  TimePoint Now() const override { return TimePoint(Nanoseconds(now_ns_.load(std::memory_order_acquire))); }
  TimePoint SleepUntil(TimePoint deadline) override;
  void Advance(Nanoseconds step);
  void Hold(bool held) { held_.store(held, std::memory_order_release); }
  // What the holder did before Hold(true) is visible to a thread that sees held() == true.
  bool held() const { return held_.load(std::memory_order_acquire); }

 private:
  std::atomic<std::int64_t> now_ns_;
  std::atomic<bool> held_{false};
};

}  // namespace foresight::rt
