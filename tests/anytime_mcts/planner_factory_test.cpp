#include "foresight/anytime_mcts/planner_factory.hpp"

#include <gtest/gtest.h>

namespace foresight::anytime_mcts {
namespace {

TEST(PlannerFactory, NamesRoundTripAndUnknownNamesAreRefused) {
  for (PlannerKind k : {PlannerKind::kMcts, PlannerKind::kGreedy, PlannerKind::kGraspOnly, PlannerKind::kVft150}) {
    EXPECT_EQ(ParsePlannerKind(PlannerName(k)), k);
  }
  try {
    ParsePlannerKind("astar");
    FAIL();
  } catch (const std::invalid_argument& e) {
    EXPECT_STREQ(e.what(), "unknown planner 'astar' (expected mcts, greedy, grasp-only or vft150)");
  }
}

TEST(PlannerFactory, BuildsEachKind) {
  PlannerConfig c;
  c.threads = 2;
  c.seed = 7;
  c.memory_bytes = 4u << 20;
  const models::PushParams p = models::DefaultPushParams();
  auto mcts = MakePlanner(PlannerKind::kMcts, c, p);
  ASSERT_NE(dynamic_cast<MctsPlanner*>(mcts.get()), nullptr);
  EXPECT_EQ(dynamic_cast<MctsPlanner*>(mcts.get())->config().threads, 2);
  auto vft = MakePlanner(PlannerKind::kVft150, c, p);
  ASSERT_NE(dynamic_cast<MctsPlanner*>(vft.get()), nullptr);
  EXPECT_EQ(dynamic_cast<MctsPlanner*>(vft.get())->config().threads, 1);
  EXPECT_EQ(dynamic_cast<MctsPlanner*>(vft.get())->config().seed, 7u);
  EXPECT_DOUBLE_EQ(dynamic_cast<MctsPlanner*>(vft.get())->config().ucb_c, Vft150Config().ucb_c);
  EXPECT_NE(dynamic_cast<GreedyPlanner*>(MakePlanner(PlannerKind::kGreedy, c, p).get()), nullptr);
  EXPECT_NE(dynamic_cast<GraspOnlyPlanner*>(MakePlanner(PlannerKind::kGraspOnly, c, p).get()), nullptr);
}

TEST(PlannerFactory, DecisionBudgets) {
  EXPECT_EQ(DecisionBudget(PlannerKind::kVft150, 200.0, std::nullopt, std::nullopt).iterations, kVft150Iterations);
  EXPECT_FALSE(DecisionBudget(PlannerKind::kVft150, 200.0, std::nullopt, std::nullopt).time_ms);
  EXPECT_EQ(DecisionBudget(PlannerKind::kMcts, 200.0, std::nullopt, std::nullopt).time_ms, 200.0);
  EXPECT_EQ(DecisionBudget(PlannerKind::kMcts, 200.0, 400, std::nullopt).iterations, 400);
  EXPECT_FALSE(DecisionBudget(PlannerKind::kMcts, 200.0, 400, std::nullopt).time_ms);
  EXPECT_EQ(DecisionBudget(PlannerKind::kMcts, 200.0, std::nullopt, 800).model_calls, 800);
}

}  // namespace
}  // namespace foresight::anytime_mcts
