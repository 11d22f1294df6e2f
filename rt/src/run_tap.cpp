#include "foresight/rt/run_tap.hpp"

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
  const auto t0 = now();
  d.plan = inner_.Plan(world, budget);
  d.decision_ms = std::chrono::duration<double, std::milli>(now() - t0).count();
  if (sink_ != nullptr) sink_->OnDecision(d);
  return d.plan;
}

}  // namespace foresight::rt
