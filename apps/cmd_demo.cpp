// foresight demo: the main job on the built-in simulator. One hard scene end to end: observe,
// plan within the budget, push or grasp, repeat; writes a storyboard (the scene before each
// action with the chosen push or grasp drawn, and the final lift) and prints actions and timings.
#include "cli_util.hpp"
#include "commands.hpp"
#include "plan_picture.hpp"

#include "foresight/bench/retrieval.hpp"
#include "foresight/sim_hil/rgbd_camera.hpp"
#include "foresight/sim_hil/suites.hpp"

#include <cmath>
#include <cstdio>
#include <memory>

namespace foresight::apps {
namespace {

struct DemoOptions {
  std::string scenario;
  std::string out = "demo-out";
  double budget_ms = 200.0;
  int threads = 2;
  int trial = 0;
  std::string params = (ConfigDir() / "push_params.yaml").string();
  std::optional<double> collision_margin_mm;
};

void RunDemo(const DemoOptions& opt) {
  const std::filesystem::path file =
      opt.scenario.empty() ? sim_hil::ScenarioRoot() / "vft" / "hard" / "test10.txt" : std::filesystem::path(opt.scenario);
  const sim_hil::Scenario scenario = sim_hil::LoadScenario(file);
  const std::filesystem::path out(opt.out);
  MakeDirectory(out);
  bench::EpisodeConfig cfg;
  cfg.budget_ms = opt.budget_ms;
  cfg.threads = opt.threads;
  cfg.params = models::LoadPushParams(opt.params);
  cfg.collision_margin_m = CollisionMargin_m(opt.collision_margin_mm, sim_hil::DefaultCollisionMarginForFile_m(file));
  std::printf("scene %s (%zu objects, collision margin %g mm), MCTS with %.0f ms per decision on %d threads\n", file.c_str(),
              scenario.objects.size(), 1000.0 * cfg.collision_margin_m, opt.budget_ms, opt.threads);

  std::vector<cv::Mat> frames;
  const bench::ActionHook hook = [&](const sim_hil::ReferenceWorld& world, const anytime_mcts::Plan& plan, int action) {
    char caption[160];
    if (plan.kind == anytime_mcts::Plan::Kind::kPush) {
      const models::Push& p = plan.pushes[0];
      std::snprintf(caption, sizeof caption, "%d: push %.0f deg %.0f mm (value %.2f)", action + 1,
                    p.direction_rad * 180.0 / models::kPi, 1000.0 * p.length_m, plan.expected_value);
      std::printf("action %d: push from (%.3f, %.3f) towards %.0f deg for %.0f mm; plan of %d push(es), expected "
                  "value %.2f; %lld iterations, %lld model calls, %.1f ms\n",
                  action + 1, p.start_W.x(), p.start_W.y(), p.direction_rad * 180.0 / models::kPi, 1000.0 * p.length_m,
                  plan.num_pushes, plan.expected_value, static_cast<long long>(plan.stats.iterations),
                  static_cast<long long>(plan.stats.model_calls), plan.stats.time_used_ms);
    } else {
      std::snprintf(caption, sizeof caption, "%d: grasp (score %.2f)", action + 1, plan.grasp.score);
      std::printf("action %d: grasp at (%.3f, %.3f), closing axis %.0f deg, fingers open %.0f mm, score %.2f; %.1f ms\n",
                  action + 1, plan.grasp.pose_W.x_m, plan.grasp.pose_W.y_m, plan.grasp.pose_W.yaw_rad * 180.0 / models::kPi,
                  1000.0 * plan.grasp.opening_m, plan.grasp.score, plan.stats.time_used_ms);
    }
    frames.push_back(DrawPlan(world, &plan, caption));
    sim_hil::WritePng((out / ("action_" + std::to_string(action + 1) + ".png")).string(), frames.back());
  };
  const bench::EpisodeResult r = bench::RunEpisode(scenario, "demo", opt.trial, cfg, nullptr, hook);
  if (r.success) {
    sim_hil::WorldConfig world_config;
    world_config.collision_margin_m = cfg.collision_margin_m;
    const sim_hil::ReferenceWorld world(scenario, world_config);
    frames.push_back(DrawBodies(world, r.lift_poses, {r.lift_pads.begin(), r.lift_pads.end()}, "lifted"));
  }
  const cv::Mat strip = Strip(frames);
  sim_hil::WritePng((out / "storyboard.png").string(), strip);
  std::printf("%s after %d action(s) (%d push(es), %d of %d grasp(s) held); decision times", r.success ? "retrieved" : "FAILED",
              r.actions, r.pushes, r.grasp_successes, r.grasp_attempts);
  for (double ms : r.decision_ms) std::printf(" %.1f", ms);
  std::printf(" ms\nstoryboard: %s\n", (out / "storyboard.png").c_str());
}

}  // namespace

void RegisterDemo(CLI::App& app) {
  auto opt = std::make_shared<DemoOptions>();
  CLI::App* sub = app.add_subcommand("demo", "Retrieve the target of one hard scene end to end in the reference world and "
                                             "write a storyboard");
  sub->add_option("--scenario", opt->scenario, "Scene file (default: the published hard scene test10)")
      ->check(CLI::ExistingFile);
  sub->add_option("--out", opt->out, "Output folder")->capture_default_str();
  sub->add_option("--budget-ms", opt->budget_ms, "Per-decision planning budget")->check(CLI::Range(1.0, 60000.0))->capture_default_str();
  sub->add_option("--threads", opt->threads, "Planner threads")->check(CLI::Range(1, 64))->capture_default_str();
  sub->add_option("--trial", opt->trial, "Trial seed (start-pose perturbation and planner seed)")->capture_default_str();
  sub->add_option("--params", opt->params, "Push model parameters")->check(CLI::ExistingFile)->capture_default_str();
  AddCollisionMarginOption(sub, &opt->collision_margin_mm);
  sub->callback([opt]() { RunDemo(*opt); });
}

}  // namespace foresight::apps
