// `foresight bench planner`: the planner on the settled start states of the 32 published scenes:
// model pushes and iterations per second by thread count, deadline overshoot by budget, plan value
// against budget for MCTS (both parallel modes), greedy and the published 150-iteration
// configuration.
#pragma once

#include "foresight/models/push_params.hpp"

#include <nlohmann/json.hpp>

#include <vector>

namespace foresight::bench {

struct PlannerBenchOptions {
  models::PushParams params;
  std::vector<int> threads = {1, 2};
  std::vector<double> overshoot_budgets_ms = {5, 20, 100, 500};
  std::vector<double> value_budgets_ms = {1, 5, 20, 100, 500, 1000};
  double throughput_budget_ms = 100.0;
  int overshoot_repeats = 2;
  bool verbose = true;
};

// JSON keys at least: pushes_per_s_1t, pushes_per_s_2t, vft150_ms_median, overshoot_ms_p99,
// value_mcts_100ms_mean, value_greedy_mean, mcts_ge_greedy_fraction.
nlohmann::json RunPlannerBench(const PlannerBenchOptions& options);

}  // namespace foresight::bench
