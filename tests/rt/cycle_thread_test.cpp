#include "foresight/rt/cycle_thread.hpp"

#include "alloc_counter.hpp"

#include <gtest/gtest.h>

#include <array>
#include <thread>
#include <utility>

namespace foresight::rt {
namespace {

using std::chrono::milliseconds;

// Records the first cycles' timings and, on chosen cycles, spends virtual time (an overrun).
class RecordingTask final : public CycleTask {
 public:
  explicit RecordingTask(VirtualClock* clock = nullptr) : clock_(clock) {}
  void Cycle(const CycleTiming& t) override {
    const std::int64_t n = count.load(std::memory_order_relaxed);
    if (n < static_cast<std::int64_t>(timings.size())) timings[static_cast<std::size_t>(n)] = t;
    if (clock_ && n < static_cast<std::int64_t>(work.size())) clock_->Advance(work[static_cast<std::size_t>(n)]);
    if (n == 10) allocations_at_10 = testing::ThreadAllocationCount();
    if (n == 2000) allocations_at_2000 = testing::ThreadAllocationCount();
    count.store(n + 1, std::memory_order_release);
  }
  void WaitFor(std::int64_t cycles) const {
    while (count.load(std::memory_order_acquire) < cycles) std::this_thread::yield();
  }

  std::array<CycleTiming, 32> timings{};
  std::array<Nanoseconds, 32> work{};
  std::atomic<std::int64_t> count{0};
  std::uint64_t allocations_at_10 = 0, allocations_at_2000 = 1;

 private:
  VirtualClock* clock_;
};

CycleConfig NormalScheduling(Nanoseconds period) {
  CycleConfig c;
  c.period = period;
  c.realtime.fifo_priority = 0;
  c.realtime.lock_memory = false;
  return c;
}

TEST(CycleThread, RunsAtAbsoluteDeadlinesOnAVirtualClock) {
  VirtualClock clock(TimePoint(milliseconds(100)));
  CycleThread cycle(clock, NormalScheduling(milliseconds(4)));
  RecordingTask task;
  const RealtimeReport report = cycle.Start(task);
  EXPECT_TRUE(report.warnings.empty());
  task.WaitFor(40);
  cycle.Stop();
  for (std::size_t k = 0; k < task.timings.size(); ++k) {
    EXPECT_EQ(task.timings[k].index, static_cast<std::int64_t>(k));
    EXPECT_EQ(task.timings[k].scheduled, TimePoint(milliseconds(104 + 4 * static_cast<int>(k))));
    EXPECT_EQ(task.timings[k].woke, task.timings[k].scheduled);
  }
  const CycleStats s = cycle.stats();
  EXPECT_GE(s.cycles, 40);
  EXPECT_EQ(s.overruns, 0);
  EXPECT_EQ(s.max_wake_latency_ns, 0);
}

TEST(CycleThread, PutsItsDeadlinesAtTheAskedPhase) {
  // Started at 100.5 ms: one period later is 104.5 ms, the next deadline at 1 ms past a multiple
  // of 4 ms is 105 ms; with phase 0.5 ms it is 104.5 ms itself.
  for (const auto& [phase_ns, first_ns] : {std::pair{1'000'000, 105'000'000}, std::pair{500'000, 104'500'000}}) {
    VirtualClock clock(TimePoint(Nanoseconds(100'500'000)));
    CycleConfig c = NormalScheduling(milliseconds(4));
    c.phase = Nanoseconds(phase_ns);
    CycleThread cycle(clock, c);
    RecordingTask task;
    cycle.Start(task);
    task.WaitFor(3);
    cycle.Stop();
    for (int k = 0; k < 3; ++k) {
      EXPECT_EQ(task.timings[static_cast<std::size_t>(k)].scheduled, TimePoint(Nanoseconds(first_ns + 4'000'000 * k)))
          << phase_ns;
    }
  }
  VirtualClock clock;
  CycleConfig c = NormalScheduling(milliseconds(4));
  c.phase = milliseconds(4);
  try {
    CycleThread bad(clock, c);
    FAIL();
  } catch (const std::invalid_argument& e) {
    EXPECT_STREQ(e.what(), "cycle: phase must be below the period (4000000 ns), got 4000000 ns");
  }
}

TEST(CycleThread, SkipsMissedPeriodsAndCountsRunsOfOverruns) {
  VirtualClock clock(TimePoint(milliseconds(0)));
  CycleThread cycle(clock, NormalScheduling(milliseconds(4)));
  RecordingTask task(&clock);
  task.work[5] = milliseconds(10);  // ends 6 ms past the next deadline: periods 6 and 7 skipped
  task.work[9] = milliseconds(6);   // two overruns in a row, one period skipped each
  task.work[10] = milliseconds(6);
  cycle.Start(task);
  task.WaitFor(20);
  cycle.Stop();
  EXPECT_EQ(task.timings[5].index, 5);
  EXPECT_EQ(task.timings[6].index, 8);
  EXPECT_EQ(task.timings[6].scheduled, TimePoint(milliseconds(4 * 9)));
  EXPECT_EQ(task.timings[9].index, 11);
  EXPECT_EQ(task.timings[10].index, 13);
  EXPECT_EQ(task.timings[11].index, 15);
  const CycleStats s = cycle.stats();
  EXPECT_EQ(s.overruns, 3);
  EXPECT_EQ(s.skipped_periods, 4);
  EXPECT_EQ(s.longest_overrun_run, 2);
  EXPECT_EQ(s.max_compute_ns, Nanoseconds(milliseconds(10)).count());
}

TEST(CycleThread, TheLoopAllocatesNothingOnItsOwnThreadAfterStart) {
  VirtualClock clock;
  CycleThread cycle(clock, NormalScheduling(milliseconds(4)));
  RecordingTask task;
  cycle.Start(task);
  task.WaitFor(2001);
  cycle.Stop();
  EXPECT_EQ(task.allocations_at_2000 - task.allocations_at_10, 0u);
}

TEST(CycleThread, RunsOnTheWallClockAndRefusesBadConfigurations) {
  WallClock clock;
  CycleThread cycle(clock, NormalScheduling(milliseconds(1)));
  RecordingTask task;
  cycle.Start(task);
  EXPECT_THROW(cycle.Start(task), std::logic_error);
  task.WaitFor(5);
  cycle.Stop();
  cycle.Stop();
  EXPECT_FALSE(cycle.running());
  for (int k = 1; k < 5; ++k)
    EXPECT_GE(task.timings[static_cast<std::size_t>(k)].woke, task.timings[static_cast<std::size_t>(k)].scheduled);
  try {
    CycleThread bad(clock, NormalScheduling(Nanoseconds(0)));
    FAIL();
  } catch (const std::invalid_argument& e) {
    EXPECT_STREQ(e.what(), "cycle: period must be positive, got 0 ns");
  }
}

TEST(Realtime, RefusalsAreWarningsNamingWhatToGrant) {
  RealtimeOptions o;
  o.fifo_priority = 0;
  o.cpu = 4000;
  const RealtimeReport r = ApplyToThisThread(o);
  EXPECT_FALSE(r.pinned);
  ASSERT_EQ(r.warnings.size(), 1u);
  EXPECT_EQ(r.warnings[0].rfind("pinning to CPU 4000 refused (", 0), 0u) << r.warnings[0];
  o.fifo_priority = 120;
  try {
    ApplyToThisThread(o);
    FAIL();
  } catch (const std::invalid_argument& e) {
    EXPECT_STREQ(e.what(), "real-time options: fifo_priority must be in 0-99 (0: normal scheduling), got 120");
  }
}

}  // namespace
}  // namespace foresight::rt
