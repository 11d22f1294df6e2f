#include "foresight/rt/run_tap.hpp"

#include <algorithm>
#include <chrono>

namespace foresight::rt {

drivers::SendStatus TappedTransport::Send(const drivers::CanFrame& frame) {
  const drivers::SendStatus status = inner_.Send(frame);
  if (sink_ != nullptr) {
    CanLogEntry e;
    e.kind = CanLogEntry::Kind::kSent;
    e.send_status = static_cast<std::uint8_t>(status);
    e.t_ns = clock_.Now().time_since_epoch().count();
    e.frame = frame;
    sink_->OnCan(e);
  }
  return status;
}

drivers::ReceiveStatus TappedTransport::Receive(drivers::CanFrame& frame) {
  const drivers::ReceiveStatus status = inner_.Receive(frame);
  if (status == drivers::ReceiveStatus::kFrame) {
    newest_received_ns_ = frame.timestamp_ns;
    ++frames_received_;
  }
  if (sink_ != nullptr) {
    CanLogEntry e;
    e.kind = status == drivers::ReceiveStatus::kFrame   ? CanLogEntry::Kind::kReceived
             : status == drivers::ReceiveStatus::kEmpty ? CanLogEntry::Kind::kNothing
                                                        : CanLogEntry::Kind::kReceiveError;
    e.t_ns = clock_.Now().time_since_epoch().count();
    if (status == drivers::ReceiveStatus::kFrame) e.frame = frame;
    sink_->OnCan(e);
  }
  return status;
}

Observation TappedObserver::Observe(std::int64_t not_before_ns) {
  Observation seen = inner_.Observe(not_before_ns);
  if (sink_ != nullptr) sink_->OnObservation(not_before_ns, clock_.Now().time_since_epoch().count(), seen);
  return seen;
}

anytime_mcts::Plan TappedPlanner::Plan(const models::PlanarWorld& world, const anytime_mcts::Budget& budget) {
  // Timed on the budget's clock, as rt::Decide times the same call around this one.
  const anytime_mcts::TimeSource* on = budget.clock;
  const auto now = [on] { return on != nullptr ? on->Now() : std::chrono::steady_clock::now(); };
  DecisionRecord d;
  d.t_ns = clock_.Now().time_since_epoch().count();
  const std::int64_t started_ns = std::chrono::steady_clock::now().time_since_epoch().count();
  const auto t0 = now();
  d.plan = inner_.Plan(world, budget);
  const auto t1 = now();
  d.decision_ms = std::chrono::duration<double, std::milli>(t1 - t0).count();
  if (profile_ != nullptr) {
    profile_->decision.Record((t1 - t0).count());
    // Each worker's search, on its own track (the planner's threads write no trace themselves).
    const int workers = std::min(d.plan.stats.threads, ControllerProfile::kPlannerRings);
    for (int t = 0; t < workers && profile_->planner_rings[0]; ++t) {
      profile_->planner_rings[static_cast<std::size_t>(t)]->Complete(
          "search", started_ns, d.plan.stats.per_thread_search_ns[static_cast<std::size_t>(t)],
          d.plan.stats.per_thread_iterations[static_cast<std::size_t>(t)]);
    }
  }
  if (sink_ != nullptr) sink_->OnDecision(d);
  return d.plan;
}

}  // namespace foresight::rt
