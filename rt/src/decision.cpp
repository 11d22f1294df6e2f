#include "foresight/rt/decision.hpp"

#include <chrono>

namespace foresight::rt {

bool UseFallback(anytime_mcts::Plan* plan) {
  if (!plan->has_fallback) return false;
  plan->kind = anytime_mcts::Plan::Kind::kPush;
  plan->pushes[0] = plan->fallback_push;
  plan->num_pushes = 1;
  return true;
}

Decision Decide(anytime_mcts::PushPlanner& planner, const models::PlanarWorld& world,
                const anytime_mcts::Budget& budget) {
  const anytime_mcts::TimeSource* clock = budget.clock;
  const auto now = [clock] { return clock != nullptr ? clock->Now() : std::chrono::steady_clock::now(); };
  Decision d;
  const auto t0 = now();
  d.plan = planner.Plan(world, budget);
  d.decision_ms = std::chrono::duration<double, std::milli>(now() - t0).count();
  if (budget.time_ms && d.decision_ms > *budget.time_ms + kLatePlanMargin_ms) {
    d.discarded = true;
    d.fallback_used = UseFallback(&d.plan);
  }
  // A search its budget starved (it began, but ran only a few iterations on the clock) knows too
  // little to beat the heuristic push: that runs instead, and the decision says so. A grasp
  // stands; a plan made without a search (no iterations) is not judged.
  if (budget.time_ms && !d.discarded && d.plan.kind == anytime_mcts::Plan::Kind::kPush && d.plan.stats.iterations > 0 &&
      d.plan.stats.iterations < kStarvedIterations) {
    d.starved = true;
    d.fallback_used = UseFallback(&d.plan);
  }
  return d;
}

}  // namespace foresight::rt
