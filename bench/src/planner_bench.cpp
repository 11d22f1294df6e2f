#include "foresight/bench/planner_bench.hpp"

#include "foresight/anytime_mcts/planner.hpp"
#include "foresight/bench/stats.hpp"
#include "foresight/sim_hil/ground_truth.hpp"
#include "foresight/sim_hil/suites.hpp"

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <thread>

namespace foresight::bench {
namespace {

using anytime_mcts::Budget;
using anytime_mcts::MctsPlanner;
using anytime_mcts::ParallelMode;
using anytime_mcts::Plan;
using anytime_mcts::PlannerConfig;

// The settled start states of the published scenes; *names receives their file stems.
std::vector<models::PlanarWorld> PublishedStates(std::vector<std::string>* names) {
  std::vector<models::PlanarWorld> states;
  for (const char* suite : {"vft-hard", "vft-simple"}) {
    for (const auto& f : sim_hil::SuiteFiles(suite)) {
      const sim_hil::ReferenceWorld world(sim_hil::LoadScenario(f));
      states.push_back(sim_hil::ObservePlanar(world));
      names->push_back(f.stem().string());
    }
  }
  return states;
}

Budget TimeBudget(double ms) {
  Budget b;
  b.time_ms = ms;
  return b;
}

// One judge for every planner's plan: its pushes played with the nominal model, each state scored
// by the decision's grasp evaluator (the one that makes the episode runner grasp). A grasp-now
// plan is worth the score now; a push plan the best discount^k * score after its k-th push
// (k >= 1), 0 once the target has left the workspace. The planners' own expected values use
// different rewards (MCTS: strict and robust; greedy: nominal) and are not comparable.
double JudgedValue(const models::PlanarWorld& world, const Plan& plan, const models::PushModel& model,
                   const models::GraspEvaluator& grasps, double discount) {
  if (plan.kind == Plan::Kind::kGraspNow) return grasps.Evaluate(world.scene, world.state).score;
  models::PlanarState state = world.state;
  double best = 0.0, factor = 1.0;
  for (int k = 0; k < plan.num_pushes; ++k) {
    const models::PushOutcome o = model.Predict(state, plan.pushes[static_cast<std::size_t>(k)], &state);
    if ((o.left_mask >> world.scene.target) & 1u) break;
    factor *= discount;
    best = std::max(best, factor * grasps.Evaluate(world.scene, state).score);
  }
  return best;
}

}  // namespace

nlohmann::json RunPlannerBench(const PlannerBenchOptions& opt) {
  std::vector<std::string> names;
  const std::vector<models::PlanarWorld> states = PublishedStates(&names);
  const std::vector<anytime_mcts::ParamParticle> particles = {{opt.params, 1.0}};
  nlohmann::json j;
  j["states"] = states.size();
  j["hardware_threads"] = std::thread::hardware_concurrency();

  // 1. Throughput: searches that never stop early, so every thread keeps pushing.
  for (int t : opt.threads) {
    PlannerConfig cfg;
    cfg.threads = t;
    cfg.stop_when_solved = false;
    cfg.memory_bytes = 128u << 20;
    MctsPlanner planner(cfg, particles);
    double seconds = 0.0;
    std::int64_t calls = 0, iterations = 0;
    for (const models::PlanarWorld& s : states) {
      const Plan p = planner.Plan(s, TimeBudget(opt.throughput_budget_ms));
      if (p.kind != Plan::Kind::kPush) continue;
      seconds += p.stats.time_used_ms / 1000.0;
      calls += p.stats.model_calls;
      iterations += p.stats.iterations;
    }
    j["pushes_per_s_" + std::to_string(t) + "t"] = static_cast<double>(calls) / seconds;
    j["iterations_per_s_" + std::to_string(t) + "t"] = static_cast<double>(iterations) / seconds;
    if (opt.verbose)
      std::printf("  throughput %d thread(s): %.0f model pushes/s\n", t, static_cast<double>(calls) / seconds);
  }
  const double p1 = j.value("pushes_per_s_1t", 0.0), p2 = j.value("pushes_per_s_2t", 0.0);
  if (p1 > 0.0 && p2 > 0.0) j["scaling_2t_over_1t"] = p2 / p1;

  // 2. Deadline overshoot (return time minus budget) at each budget, 2 threads.
  {
    PlannerConfig cfg;
    cfg.threads = opt.threads.back();
    cfg.stop_when_solved = false;
    MctsPlanner planner(cfg, particles);
    std::vector<double> all;
    nlohmann::json by_budget = nlohmann::json::object();
    for (double budget : opt.overshoot_budgets_ms) {
      std::vector<double> over;
      for (int r = 0; r < opt.overshoot_repeats; ++r) {
        for (const models::PlanarWorld& s : states) {
          const Plan p = planner.Plan(s, TimeBudget(budget));
          if (p.kind != Plan::Kind::kPush) continue;
          over.push_back(p.stats.time_used_ms - budget);
        }
      }
      all.insert(all.end(), over.begin(), over.end());
      by_budget[std::to_string(static_cast<int>(budget)) + "ms"] = {{"p50", Median(over)},
                                                                    {"p99", Percentile(over, 99)},
                                                                    {"max", Percentile(over, 100)},
                                                                    {"samples", over.size()}};
      if (opt.verbose)
        std::printf("  overshoot at %4.0f ms: p50 %.3f p99 %.3f max %.3f ms\n", budget, Median(over),
                    Percentile(over, 99), Percentile(over, 100));
    }
    j["overshoot_ms"] = by_budget;
    j["overshoot_ms_p99"] = Percentile(all, 99);
    j["overshoot_ms_max"] = Percentile(all, 100);
  }

  // 3. Plan value under the common judge: greedy (every single push), the published
  // configuration, MCTS by budget and parallel mode.
  const PlannerConfig defaults;
  std::vector<models::PushModel> judges;
  judges.reserve(states.size());
  for (const models::PlanarWorld& s : states)
    judges.emplace_back(s.scene, opt.params, models::PusherGeometry{}, defaults.model);
  const models::GraspEvaluator decision_grasps(defaults.grasp);
  auto judged = [&](std::size_t i, const Plan& p) {
    return JudgedValue(states[i], p, judges[i], decision_grasps, defaults.discount);
  };
  std::vector<double> greedy_values, vft_values, vft_ms;
  {
    anytime_mcts::GreedyPlanner greedy(defaults, opt.params);
    MctsPlanner vft(anytime_mcts::Vft150Config(), particles);
    Budget vft_budget;
    vft_budget.iterations = anytime_mcts::kVft150Iterations;
    for (std::size_t i = 0; i < states.size(); ++i) {
      greedy_values.push_back(judged(i, greedy.Plan(states[i], TimeBudget(1e9))));
      const Plan p = vft.Plan(states[i], vft_budget);
      vft_values.push_back(judged(i, p));
      if (p.kind == Plan::Kind::kPush) vft_ms.push_back(p.stats.time_used_ms);
    }
  }
  j["value_judge"] = "plan played with the nominal model, best discount^k x decision grasp score after push k";
  j["value_greedy_mean"] = Mean(greedy_values);
  j["value_vft150_mean"] = Mean(vft_values);
  j["vft150_ms_median"] = Median(vft_ms);
  j["vft150_ms_max"] = Percentile(vft_ms, 100);
  if (opt.verbose)
    std::printf("  greedy value %.3f, vft150 value %.3f in %.1f ms (median)\n", Mean(greedy_values), Mean(vft_values),
                Median(vft_ms));
  for (ParallelMode mode : {ParallelMode::kRootParallel, ParallelMode::kSharedTree}) {
    const std::string name = mode == ParallelMode::kRootParallel ? "root" : "shared";
    PlannerConfig cfg;
    cfg.threads = opt.threads.back();
    cfg.mode = mode;
    MctsPlanner planner(cfg, particles);
    nlohmann::json curve = nlohmann::json::object();
    for (double budget : opt.value_budgets_ms) {
      std::vector<double> values;
      std::vector<std::string> below;
      for (std::size_t i = 0; i < states.size(); ++i) {
        const double v = judged(i, planner.Plan(states[i], TimeBudget(budget)));
        values.push_back(v);
        if (v < greedy_values[i] - 1e-9) below.push_back(names[i]);
      }
      const double ge = 1.0 - static_cast<double>(below.size()) / static_cast<double>(states.size());
      curve[std::to_string(static_cast<int>(budget)) + "ms"] = {
          {"value_mean", Mean(values)}, {"ge_greedy_fraction", ge}, {"below_greedy", below}};
      if (mode == ParallelMode::kRootParallel && budget == 100.0) {
        j["value_mcts_100ms_mean"] = Mean(values);
        j["mcts_ge_greedy_fraction"] = ge;
      }
      if (opt.verbose)
        std::printf("  %s-parallel MCTS at %4.0f ms: value %.3f, >= greedy on %zu of %zu\n", name.c_str(), budget,
                    Mean(values), states.size() - below.size(), states.size());
    }
    j["value_by_budget_" + name] = curve;
  }
  return j;
}

}  // namespace foresight::bench
