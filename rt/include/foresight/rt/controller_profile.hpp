// What the controller's time goes to: one latency histogram per figure, each written by one
// thread, always on (a histogram record costs a few nanoseconds); and, with a trace, an event
// ring per thread that `foresight run --profile` drains into a Chrome trace (Perfetto).
//
//   cycle_wakeup   cycle       woke - scheduled deadline (wall clock only; in lockstep the clock jumps)
//   cycle_compute  cycle       Read through Write, the cycle's own work (budget: the period)
//   can_rx_to_tx   cycle       the newest frame's kernel arrival to the end of Write (budget: the
//                              period); in lockstep from the start of Read (the bus is virtual)
//   perception     perception  frame capture to the estimate published; in lockstep from the grab
//   decision       mission     request to plan (budget: the per-decision budget + 5 ms)
//   data_age       mission     capture of the frame a plan used to the plan (controller's clock)
//   end_to_end     cycle       capture of that frame to the first set point of its motion
//                              (controller's clock: virtual time in lockstep)
//
// Threads: each histogram and ring has the one writer named above; any thread may snapshot.
#pragma once

#include "foresight/rt/latency_histogram.hpp"
#include "foresight/rt/latency_report.hpp"
#include "foresight/rt/trace.hpp"

#include <array>
#include <cstdint>
#include <memory>

namespace foresight::rt {

struct ControllerProfile {
  // `trace`: make the rings (capacity records each); without, the rings are null and nothing is traced.
  ControllerProfile(std::int64_t period_ns, double decision_budget_ms, bool trace,
                    std::size_t ring_records = std::size_t{1} << 16);

  LatencyHistogram cycle_wakeup, cycle_compute, can_rx_to_tx, perception, decision, data_age, end_to_end;

  // Trace rings by writer thread (null without a trace). The planner rings stand for its worker
  // threads: the mission writes each worker's search span there when the plan comes back.
  static constexpr int kPlannerRings = 8;
  std::unique_ptr<TraceRing> cycle_ring, mission_ring, perception_ring;
  std::array<std::unique_ptr<TraceRing>, kPlannerRings> planner_rings;

  // The seven figures as a report (any thread).
  LatencyReport Report() const;
};

}  // namespace foresight::rt
