// foresight demo: the main job on the built-in simulator. Until the planner lands it runs a hard
// scene with one scripted push aimed at the target and one grasp on the target's new pose.
#include "cli_util.hpp"
#include "commands.hpp"
#include "snapshot.hpp"

#include "foresight/sim_hil/reference_world.hpp"
#include "foresight/sim_hil/suites.hpp"

#include <cmath>
#include <cstdio>
#include <memory>

namespace foresight::apps {
namespace {

struct DemoOptions {
  std::string scenario;
  std::string out = "demo-out";
};

void RunDemo(const DemoOptions& opt) {
  const std::filesystem::path file =
      opt.scenario.empty() ? sim_hil::ScenarioRoot() / "vft" / "hard" / "test01.txt" : std::filesystem::path(opt.scenario);
  const sim_hil::Scenario scenario = sim_hil::LoadScenario(file);
  sim_hil::ReferenceWorld world(scenario);
  sim_hil::SceneRenderer renderer;
  const std::filesystem::path out(opt.out);
  WriteSnapshot(out / "00_initial", world, renderer, "initial");
  const sim_hil::ObjectPose target = world.Pose(world.target_index());
  std::printf("scene %s: %d objects, target %s at (%.3f, %.3f)\n", file.c_str(), world.num_objects(),
              std::string(models::GetShape(scenario.objects[0].shape).name).c_str(), target.p_W.x(), target.p_W.y());

  // Scripted push: along the target's long axis, from the first start where the gripper can descend.
  const double dir = target.yaw_rad + models::kPi / 2;
  const Eigen::Vector2d d(std::cos(dir), std::sin(dir));
  sim_hil::PushCommand push{target.p_W.head<2>(), dir, 0.1, 0.01};
  for (double back = 0.03; back < 0.2 && !world.PushDescentBlockers(push).empty(); back += 0.005) {
    push.start_W = target.p_W.head<2>() - back * d;
  }
  const sim_hil::ActionReport p = world.Push(push);
  std::printf("action 1: push from (%.3f, %.3f) towards %.0f deg for %.2f m: %zu object(s) moved\n", push.start_W.x(),
              push.start_W.y(), dir * 180.0 / models::kPi, push.length_m, p.moved.size());
  WriteSnapshot(out / "01_push", world, renderer, "push");

  const sim_hil::ObjectPose moved = world.Pose(world.target_index());
  const sim_hil::GraspReport g = world.Grasp({moved.p_W.head<2>(), moved.yaw_rad});
  std::printf("action 2: grasp at (%.3f, %.3f): %s\n", moved.p_W.x(), moved.p_W.y(),
              g.status == sim_hil::ActionStatus::kBlockedOnDescent ? "blocked on descent"
              : g.success                                          ? "target lifted"
                                                                   : "failed");
  WriteSnapshot(out / "02_grasp", world, renderer, "grasp");
  std::printf("images and poses in %s/\n", out.c_str());
}

}  // namespace

void RegisterDemo(CLI::App& app) {
  auto opt = std::make_shared<DemoOptions>();
  CLI::App* sub = app.add_subcommand("demo", "Run one hard scene end to end in the reference world and write pictures");
  sub->add_option("--scenario", opt->scenario, "Scene file (default: the published hard scene test01)")
      ->check(CLI::ExistingFile);
  sub->add_option("--out", opt->out, "Output folder")->capture_default_str();
  sub->callback([opt]() { RunDemo(*opt); });
}

}  // namespace foresight::apps
