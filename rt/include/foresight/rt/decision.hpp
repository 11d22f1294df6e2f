// One decision: the planner asked with the per-decision budget, timed from the request on the
// budget's clock (the steady clock unless the budget names one). A plan that comes back later
// than the time budget + 5 ms is not used: the planner's fallback (its heuristic first push,
// known before the search began) is, when it has one. The mission decides with it, and so does
// the direct harness that cross-checks the controller (bench::RunEpisode). Not real-time.
#pragma once

#include "foresight/anytime_mcts/planner.hpp"

namespace foresight::rt {

inline constexpr double kLatePlanMargin_ms = 5.0;
// A time-budgeted push search that ran fewer iterations than this is starved (see Decide).
inline constexpr std::int64_t kStarvedIterations = 8;

struct Decision {
  anytime_mcts::Plan plan;
  double decision_ms = 0.0;    // from the request to the plan, on the budget's clock
  bool discarded = false;      // later than budget + kLatePlanMargin_ms
  bool fallback_used = false;  // ... and the fallback push runs instead
  bool starved = false;        // a push from fewer than kStarvedIterations iterations (time budget)
};

// Makes `plan` the planner's fallback push (when it has one); false when it has none.
bool UseFallback(anytime_mcts::Plan* plan);

Decision Decide(anytime_mcts::PushPlanner& planner, const models::PlanarWorld& world,
                const anytime_mcts::Budget& budget);

}  // namespace foresight::rt
