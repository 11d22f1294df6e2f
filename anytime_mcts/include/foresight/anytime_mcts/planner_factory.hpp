// The planners by name, as the controller, the benchmarks and the command line choose them, and
// the budget each runs to.
#pragma once

#include "foresight/anytime_mcts/planner.hpp"

#include <memory>
#include <string>

namespace foresight::anytime_mcts {

enum class PlannerKind : std::uint8_t { kMcts, kGreedy, kGraspOnly, kVft150 };
PlannerKind ParsePlannerKind(const std::string& name);  // throws std::invalid_argument naming the choices
std::string PlannerName(PlannerKind kind);              // "mcts", "greedy", "grasp-only", "vft150"

// Builds a planner of `kind`. MCTS takes `config` as it is. Greedy takes it with candidates on
// every object (GreedyConfig). The published configuration is Vft150Config() with config's seed
// and grasp threshold. Grasp-only uses config.grasp. `params` is the push model's.
std::unique_ptr<PushPlanner> MakePlanner(PlannerKind kind, const PlannerConfig& config,
                                         const models::PushParams& params);

// The budget a decision of `kind` runs to: 150 iterations for the published configuration; else
// the iteration or model-call budget when one is given, else time_ms on `clock`.
Budget DecisionBudget(PlannerKind kind, double time_ms, std::optional<std::int64_t> iterations,
                      std::optional<std::int64_t> model_calls, const TimeSource* clock = nullptr);

}  // namespace foresight::anytime_mcts
