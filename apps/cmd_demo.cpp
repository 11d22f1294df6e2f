// foresight demo: the main job on the built-in simulator. One hard scene end to end through the
// controller: rt::Controller drives the simulated robot over a virtual CAN bus and sees rendered
// camera frames through its perception thread, as `foresight run --sim` does; writes a storyboard
// (the scene before each action with the chosen push or grasp drawn, and the final lift) and
// prints actions and timings.
#include "cli_util.hpp"
#include "commands.hpp"
#include "plan_picture.hpp"

#include "foresight/bench/retrieval.hpp"
#include "foresight/bench/sim_robot.hpp"
#include "foresight/rt/robot_config.hpp"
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
  std::string params;  // empty: push_params.yaml in the data folder
  std::optional<double> collision_margin_mm;
};

// "action 1: push from (x, y) towards 34 deg for 150 mm; ..." and the storyboard caption.
std::string Describe(const anytime_mcts::Plan& plan, int action, std::string* caption) {
  char line[320], cap[160];
  if (plan.kind == anytime_mcts::Plan::Kind::kPush) {
    const models::Push& p = plan.pushes[0];
    std::snprintf(cap, sizeof cap, "%d: push %.0f deg %.0f mm (value %.2f)", action,
                  p.direction_rad * 180.0 / models::kPi, 1000.0 * p.length_m, plan.expected_value);
    std::snprintf(line, sizeof line,
                  "action %d: push from (%.3f, %.3f) towards %.0f deg for %.0f mm; plan of %d push(es), "
                  "expected value %.2f; %lld iterations, %lld model calls, %.1f ms",
                  action, p.start_W.x(), p.start_W.y(), p.direction_rad * 180.0 / models::kPi, 1000.0 * p.length_m,
                  plan.num_pushes, plan.expected_value, static_cast<long long>(plan.stats.iterations),
                  static_cast<long long>(plan.stats.model_calls), plan.stats.time_used_ms);
  } else {
    std::snprintf(cap, sizeof cap, "%d: grasp (score %.2f)", action, plan.grasp.score);
    std::snprintf(line, sizeof line,
                  "action %d: grasp at (%.3f, %.3f), closing axis %.0f deg, fingers open %.0f mm, "
                  "score %.2f; %.1f ms",
                  action, plan.grasp.pose_W.x_m, plan.grasp.pose_W.y_m, plan.grasp.pose_W.yaw_rad * 180.0 / models::kPi,
                  1000.0 * plan.grasp.opening_m, plan.grasp.score, plan.stats.time_used_ms);
  }
  *caption = cap;
  return line;
}

void RunDemo(const DemoOptions& opt) {
  const std::filesystem::path file = opt.scenario.empty() ? DefaultScene() : std::filesystem::path(opt.scenario);
  const sim_hil::Scenario scenario = sim_hil::LoadScenario(file);
  const std::filesystem::path out(opt.out);
  MakeDirectory(out);
  // The controller as `foresight run --sim` configures it, with the demo's planner settings.
  rt::RobotConfig config = [] {
    try {
      return rt::LoadRobotConfig(ConfigFileOr("", "robot.yaml"));
    } catch (const rt::RobotConfigError& e) {
      throw CommandError(e.what());
    }
  }();
  bench::EpisodeConfig episode;
  episode.threads = opt.threads;
  episode.grasp_threshold = config.grasp_threshold;
  episode.params = models::LoadPushParams(ConfigFileOr(opt.params, "push_params.yaml"));
  const std::unique_ptr<anytime_mcts::PushPlanner> planner =
      bench::MakeEpisodePlanner(episode, static_cast<std::uint64_t>(opt.trial));
  config.controller.mission.budget =
      anytime_mcts::DecisionBudget(episode.planner, opt.budget_ms, std::nullopt, std::nullopt);
  config.controller.mission.push_params = episode.params;

  sim_hil::WorldConfig wc;
  wc.collision_margin_m = CollisionMargin_m(opt.collision_margin_mm, sim_hil::DefaultCollisionMarginForFile_m(file));
  sim_hil::ReferenceWorld world(scenario, wc, sim_hil::Perturbation{static_cast<std::uint64_t>(opt.trial)});
  const rt::CameraObserverConfig seeing = rt::CameraObserverSettings(config.camera, wc.collision_margin_m);
  sim_hil::CameraConfig frames;
  frames.noise.enabled = true;
  frames.noise.seed = static_cast<std::uint64_t>(opt.trial);
  bench::SimulatedCell cell(world, config.controller, *planner, static_cast<std::uint64_t>(opt.trial) + 1, seeing,
                            frames);
  std::printf(
      "scene %s (%zu objects, collision margin %g mm), MCTS with %.0f ms per decision on %d threads, through the "
      "controller (simulated robot over CAN, camera frames through perception)\n",
      file.c_str(), scenario.objects.size(), 1000.0 * wc.collision_margin_m, opt.budget_ms, opt.threads);

  // Each decision is drawn on the world as it stands then (lockstep: time is held while deciding).
  std::vector<cv::Mat> storyboard;
  cell.controller().SetDecisionHook([&](const rt::Observation&, const anytime_mcts::Plan& plan, int action) {
    std::string caption;
    std::printf("%s\n", Describe(plan, action, &caption).c_str());
    std::fflush(stdout);
    storyboard.push_back(DrawPlan(world, &plan, caption));
    sim_hil::WritePng((out / ("action_" + std::to_string(action) + ".png")).string(), storyboard.back());
  });
  const rt::ControllerReport report = cell.controller().Run();
  const rt::MissionResult& r = report.mission;
  if (r.success) storyboard.push_back(DrawBodies(world, world.Poses(), {}, "lifted"));
  if (!storyboard.empty()) sim_hil::WritePng((out / "storyboard.png").string(), Strip(storyboard));
  std::printf("%s after %d action(s) (%d push(es), %d of %d grasp(s) held); decision times",
              r.success ? "retrieved" : "FAILED", r.actions, r.pushes, r.grasp_successes, r.grasp_attempts);
  for (const rt::MissionAction& a : r.log) std::printf(" %.1f", a.decision_ms);
  std::printf(" ms\n");
  if (!r.success) throw CommandError("demo: not retrieved: " + r.reason);
  std::printf("storyboard: %s\n", (out / "storyboard.png").c_str());
}

}  // namespace

void RegisterDemo(CLI::App& app) {
  auto opt = std::make_shared<DemoOptions>();
  CLI::App* sub = app.add_subcommand("demo",
                                     "Retrieve the target of one hard scene end to end through the controller "
                                     "(simulated robot) and write a storyboard");
  sub->add_option("--scenario", opt->scenario, "Scene file (default: the published hard scene test10)")
      ->check(CLI::ExistingFile);
  sub->add_option("--out", opt->out, "Output folder")->capture_default_str();
  sub->add_option("--budget-ms", opt->budget_ms, "Per-decision planning budget")
      ->check(CLI::Range(1.0, 60000.0))
      ->capture_default_str();
  sub->add_option("--threads", opt->threads, "Planner threads")->check(CLI::Range(1, 64))->capture_default_str();
  sub->add_option("--trial", opt->trial, "Trial seed (start-pose perturbation and planner seed)")
      ->capture_default_str();
  sub->add_option("--params", opt->params, "Push model parameters")
      ->check(CLI::ExistingFile)
      ->default_str(DataDefault("push_params.yaml"));
  AddCollisionMarginOption(sub, &opt->collision_margin_mm);
  sub->callback([opt]() { RunDemo(*opt); });
}

}  // namespace foresight::apps
