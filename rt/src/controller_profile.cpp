#include "foresight/rt/controller_profile.hpp"

#include "foresight/rt/decision.hpp"

namespace foresight::rt {

ControllerProfile::ControllerProfile(std::int64_t period_ns, double decision_budget_ms, bool trace,
                                     std::size_t ring_records)
    : cycle_compute(period_ns),
      can_rx_to_tx(period_ns),
      decision(decision_budget_ms > 0.0 ? static_cast<std::int64_t>((decision_budget_ms + kLatePlanMargin_ms) * 1e6)
                                        : 0) {
  if (!trace) return;
  cycle_ring = std::make_unique<TraceRing>(ring_records);
  mission_ring = std::make_unique<TraceRing>(ring_records);
  perception_ring = std::make_unique<TraceRing>(ring_records);
  for (auto& ring : planner_rings) ring = std::make_unique<TraceRing>(ring_records / 8);
}

LatencyReport ControllerProfile::Report() const {
  LatencyReport r;
  r.entries.push_back(MakeLatencyEntry("cycle_wakeup", "cycle wake-up latency: woke - scheduled deadline (wall clock)",
                                       cycle_wakeup, "us"));
  r.entries.push_back(MakeLatencyEntry("cycle_compute", "cycle compute: Read through Write", cycle_compute, "us"));
  r.entries.push_back(MakeLatencyEntry("can_rx_to_tx", "CAN receive to send within a cycle", can_rx_to_tx, "us"));
  r.entries.push_back(
      MakeLatencyEntry("perception", "perception: frame capture to estimate published", perception, "ms"));
  r.entries.push_back(MakeLatencyEntry("decision", "planner decision: request to plan", decision, "ms"));
  r.entries.push_back(MakeLatencyEntry("data_age", "data age at decision: frame capture to plan", data_age, "ms"));
  r.entries.push_back(MakeLatencyEntry("end_to_end", "end to end: frame capture to the first set point of its motion",
                                       end_to_end, "ms"));
  return r;
}

}  // namespace foresight::rt
