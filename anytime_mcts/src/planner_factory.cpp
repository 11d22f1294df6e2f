#include "foresight/anytime_mcts/planner_factory.hpp"

#include <stdexcept>

namespace foresight::anytime_mcts {

PlannerKind ParsePlannerKind(const std::string& name) {
  if (name == "mcts") return PlannerKind::kMcts;
  if (name == "greedy") return PlannerKind::kGreedy;
  if (name == "grasp-only") return PlannerKind::kGraspOnly;
  if (name == "vft150") return PlannerKind::kVft150;
  throw std::invalid_argument("unknown planner '" + name + "' (expected mcts, greedy, grasp-only or vft150)");
}

std::string PlannerName(PlannerKind kind) {
  switch (kind) {
    case PlannerKind::kMcts:
      return "mcts";
    case PlannerKind::kGreedy:
      return "greedy";
    case PlannerKind::kGraspOnly:
      return "grasp-only";
    case PlannerKind::kVft150:
      return "vft150";
  }
  return "?";
}

std::unique_ptr<PushPlanner> MakePlanner(PlannerKind kind, const PlannerConfig& config,
                                         const models::PushParams& params) {
  switch (kind) {
    case PlannerKind::kMcts:
      return std::make_unique<MctsPlanner>(config, std::vector<ParamParticle>{{params, 1.0}});
    case PlannerKind::kVft150: {
      PlannerConfig v = Vft150Config();
      v.grasp_threshold = config.grasp_threshold;
      v.seed = config.seed;
      v.worker_cpus = config.worker_cpus;
      v.memory_bytes = std::min<std::size_t>(config.memory_bytes, 16u << 20);
      return std::make_unique<MctsPlanner>(v, std::vector<ParamParticle>{{params, 1.0}});
    }
    case PlannerKind::kGreedy: {
      PlannerConfig g = config;
      g.candidates.target_only_pushes = GreedyConfig(config.threads).candidates.target_only_pushes;
      return std::make_unique<GreedyPlanner>(g, params);
    }
    case PlannerKind::kGraspOnly:
      return std::make_unique<GraspOnlyPlanner>(config.grasp);
  }
  return nullptr;
}

Budget DecisionBudget(PlannerKind kind, double time_ms, std::optional<std::int64_t> iterations,
                      std::optional<std::int64_t> model_calls, const TimeSource* clock) {
  Budget b;
  b.clock = clock;
  if (kind == PlannerKind::kVft150) {
    b.iterations = kVft150Iterations;
  } else if (iterations) {
    b.iterations = iterations;
  } else if (model_calls) {
    b.model_calls = model_calls;
  } else {
    b.time_ms = time_ms;
  }
  return b;
}

}  // namespace foresight::anytime_mcts
