// foresight plan: one planning decision on a scene's settled start state.
#include "cli_util.hpp"
#include "commands.hpp"
#include "plan_picture.hpp"

#include "foresight/bench/retrieval.hpp"
#include "foresight/sim_hil/ground_truth.hpp"
#include "foresight/sim_hil/rgbd_camera.hpp"
#include "foresight/sim_hil/suites.hpp"

#include <cstdio>
#include <memory>

namespace foresight::apps {
namespace {

nlohmann::json PlanJson(const anytime_mcts::Plan& plan) {
  nlohmann::json pushes = nlohmann::json::array();
  for (int i = 0; i < plan.num_pushes; ++i) {
    const models::Push& p = plan.pushes[static_cast<std::size_t>(i)];
    pushes.push_back({{"start", {p.start_W.x(), p.start_W.y()}},
                      {"direction_rad", p.direction_rad},
                      {"length_m", p.length_m},
                      {"height_m", p.height_m}});
  }
  const anytime_mcts::PlanStats& s = plan.stats;
  nlohmann::json per_thread = nlohmann::json::array();
  for (int t = 0; t < s.threads; ++t) per_thread.push_back(s.per_thread_iterations[static_cast<std::size_t>(t)]);
  return {{"kind", plan.kind == anytime_mcts::Plan::Kind::kGraspNow ? "grasp" : "push"},
          {"expected_value", plan.expected_value},
          {"grasp",
           {{"x", plan.grasp.pose_W.x_m},
            {"y", plan.grasp.pose_W.y_m},
            {"yaw_rad", plan.grasp.pose_W.yaw_rad},
            {"opening_m", plan.grasp.opening_m},
            {"score", plan.grasp.score}}},
          {"pushes", pushes},
          {"stats",
           {{"iterations", s.iterations},
            {"model_calls", s.model_calls},
            {"nodes", s.nodes},
            {"depth_reached", s.depth_reached},
            {"time_used_ms", s.time_used_ms},
            {"threads", s.threads},
            {"per_thread_iterations", per_thread},
            {"node_cap_reached", s.node_cap_reached},
            {"used_fallback", s.used_fallback}}}};
}

}  // namespace

void RegisterPlan(CLI::App& app) {
  struct Options {
    std::string scenario;
    std::string planner = "mcts";
    double budget_ms = 200.0;
    int threads = 2;
    std::uint64_t seed = 0;
    bool json = false;
    std::string picture;
    std::string params;  // empty: push_params.yaml in the data folder
    std::optional<double> collision_margin_mm;
  };
  auto opt = std::make_shared<Options>();
  CLI::App* sub = app.add_subcommand("plan", "Plan one decision on a scene's settled start state and print the plan");
  sub->add_option("--scenario", opt->scenario, "Scene file")->required()->check(CLI::ExistingFile);
  sub->add_option("--planner", opt->planner, "mcts, greedy, grasp-only or vft150")->capture_default_str();
  sub->add_option("--budget-ms", opt->budget_ms, "Decision budget")
      ->check(CLI::Range(0.1, 600000.0))
      ->capture_default_str();
  sub->add_option("--threads", opt->threads, "Planner threads")->check(CLI::Range(1, 64))->capture_default_str();
  sub->add_option("--seed", opt->seed, "Planner seed")->capture_default_str();
  sub->add_flag("--json", opt->json, "Print the plan as JSON (nothing else on stdout)");
  sub->add_option("--picture", opt->picture, "Write the scene with the planned pushes drawn (PNG)");
  sub->add_option("--params", opt->params, "Push model parameters")
      ->check(CLI::ExistingFile)
      ->default_str(DataDefault("push_params.yaml"));
  AddCollisionMarginOption(sub, &opt->collision_margin_mm);
  sub->callback([opt]() {
    bench::EpisodeConfig cfg;
    try {
      cfg.planner = anytime_mcts::ParsePlannerKind(opt->planner);
    } catch (const std::invalid_argument& e) {
      throw CommandError(std::string("--planner: ") + e.what());
    }
    cfg.threads = opt->threads;
    cfg.params = models::LoadPushParams(ConfigFileOr(opt->params, "push_params.yaml"));
    const sim_hil::Scenario scenario = sim_hil::LoadScenario(opt->scenario);
    sim_hil::WorldConfig world_config;
    world_config.collision_margin_m =
        CollisionMargin_m(opt->collision_margin_mm, sim_hil::DefaultCollisionMarginForFile_m(opt->scenario));
    const sim_hil::ReferenceWorld world(scenario, world_config);
    const models::PlanarWorld planar = sim_hil::ObservePlanar(world);
    const std::unique_ptr<anytime_mcts::PushPlanner> planner = bench::MakeEpisodePlanner(cfg, opt->seed);
    const anytime_mcts::Budget budget =
        anytime_mcts::DecisionBudget(cfg.planner, opt->budget_ms, std::nullopt, std::nullopt);
    const anytime_mcts::Plan plan = planner->Plan(planar, budget);
    if (opt->json) {
      std::printf("%s\n", PlanJson(plan).dump(2).c_str());
    } else {
      if (plan.kind == anytime_mcts::Plan::Kind::kGraspNow) {
        std::printf("grasp now at (%.4f, %.4f), closing axis %.1f deg, fingers open %.0f mm, score %.2f\n",
                    plan.grasp.pose_W.x_m, plan.grasp.pose_W.y_m, plan.grasp.pose_W.yaw_rad * 180.0 / models::kPi,
                    1000.0 * plan.grasp.opening_m, plan.grasp.score);
      } else {
        for (int i = 0; i < plan.num_pushes; ++i) {
          const models::Push& p = plan.pushes[static_cast<std::size_t>(i)];
          std::printf("%s push from (%.4f, %.4f) towards %.1f deg for %.0f mm\n", i == 0 ? "first" : "then ",
                      p.start_W.x(), p.start_W.y(), p.direction_rad * 180.0 / models::kPi, 1000.0 * p.length_m);
        }
      }
      const anytime_mcts::PlanStats& s = plan.stats;
      std::printf(
          "expected value %.3f; %lld iterations, %lld model calls, %lld nodes, depth %d, %.2f ms on %d thread(s)%s\n",
          plan.expected_value, static_cast<long long>(s.iterations), static_cast<long long>(s.model_calls),
          static_cast<long long>(s.nodes), s.depth_reached, s.time_used_ms, s.threads,
          s.used_fallback ? " (heuristic fallback)" : "");
    }
    if (!opt->picture.empty()) sim_hil::WritePng(opt->picture, DrawPlan(world, &plan, opt->planner));
  });
}

}  // namespace foresight::apps
