// Plans one decision (and records one latency, through foresight::rt) for a target beside one neighbour, through the
// installed libraries.
#include "foresight/anytime_mcts/planner_factory.hpp"
#include "foresight/models/push_params.hpp"
#include "foresight/models/world_state.hpp"
#include "foresight/rt/latency_histogram.hpp"

#include <cstdio>

int main() {
  namespace fa = foresight::anytime_mcts;
  namespace fm = foresight::models;
  fm::PlanarWorld world;
  for (const double x_m : {0.50, 0.56}) {
    world.scene.objects.push_back(fm::MakeObjectModel(fm::ShapeClass::kCube, Eigen::Matrix3d::Identity(), nullptr));
    world.state.pose(world.state.num_objects++) = {x_m, 0.0, 0.0};
  }
  fa::PlannerConfig config;
  auto planner = fa::MakePlanner(fa::PlannerKind::kMcts, config, fm::DefaultPushParams());
  fa::Budget budget;
  budget.iterations = 50;
  const fa::Plan plan = planner->Plan(world, budget);
  foresight::rt::LatencyHistogram histogram;
  histogram.Record(1000);
  std::printf("consumer: plan kind %d, expected value %.2f\n", static_cast<int>(plan.kind), plan.expected_value);
  return plan.expected_value >= 0.0 && plan.expected_value <= 1.0 && histogram.Snapshot().count == 1 ? 0 : 1;
}
