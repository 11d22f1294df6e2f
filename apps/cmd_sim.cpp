// foresight sim: load a scene into the reference world, run pushes and grasps, write images.
#include "cli_util.hpp"
#include "commands.hpp"
#include "snapshot.hpp"

#include "foresight/sim_hil/reference_world.hpp"
#include "foresight/sim_hil/suites.hpp"

#include <chrono>
#include <cmath>
#include <cstdio>
#include <memory>

namespace foresight::apps {
namespace {

struct SimOptions {
  std::string scenario;
  std::string out;
  std::optional<std::uint64_t> seed;
  bool depth_noise = false;
  std::optional<double> collision_margin_mm;
};

std::string Ids(const std::vector<int>& ids) {
  std::string s = "[";
  for (std::size_t i = 0; i < ids.size(); ++i) {
    if (i > 0) s += ',';
    s += std::to_string(ids[i]);
  }
  return s + "]";
}

void RunSim(const SimOptions& opt, const CLI::App& sub) {
  // Actions in command-line order, all parsed before anything runs.
  std::vector<std::pair<bool, std::vector<double>>> actions;
  {
    std::size_t push_i = 0, grasp_i = 0;
    const auto pushes = sub.get_option("--push")->as<std::vector<std::string>>();
    const auto grasps = sub.get_option("--grasp")->as<std::vector<std::string>>();
    for (const CLI::Option* o : sub.parse_order()) {
      if (o->get_name() == "--push" && push_i < pushes.size())
        actions.emplace_back(true, ParseNumberList(pushes[push_i++], 4, "--push", "X,Y,DIR_DEG,LEN_M"));
      if (o->get_name() == "--grasp" && grasp_i < grasps.size())
        actions.emplace_back(false, ParseNumberList(grasps[grasp_i++], 3, "--grasp", "X,Y,YAW_DEG"));
    }
  }
  const sim_hil::Scenario scenario = sim_hil::LoadScenario(opt.scenario);
  std::optional<sim_hil::Perturbation> perturbation;
  if (opt.seed) perturbation = sim_hil::Perturbation{*opt.seed};
  sim_hil::WorldConfig config;
  config.collision_margin_m =
      CollisionMargin_m(opt.collision_margin_mm, sim_hil::DefaultCollisionMarginForFile_m(opt.scenario));
  sim_hil::ReferenceWorld world(scenario, config, perturbation);
  sim_hil::CameraConfig camera;
  camera.noise.enabled = opt.depth_noise;
  camera.noise.seed = opt.seed.value_or(0);
  sim_hil::SceneRenderer renderer(camera);
  const std::filesystem::path out(opt.out);
  WriteSnapshot(out / "00_initial", world, renderer, "initial");
  std::printf("scene %s: %d objects settled (collision margin %g mm), target %s at (%.4f, %.4f)\n",
              scenario.source.c_str(), world.num_objects(), 1000.0 * config.collision_margin_m,
              std::string(models::GetShape(scenario.objects[0].shape).name).c_str(), world.Pose(0).p_W.x(),
              world.Pose(0).p_W.y());

  int step = 0;
  for (const auto& [is_push, v] : actions) {
    ++step;
    const auto t0 = std::chrono::steady_clock::now();
    std::string line;
    char buf[512];
    if (is_push) {
      models::Push cmd{{v[0], v[1]}, v[2] * models::kPi / 180.0, v[3], 0.01};
      const sim_hil::ActionReport r = world.Push(cmd);
      if (r.status == sim_hil::ActionStatus::kInvalid) throw CommandError(r.message);
      const double ms = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
      std::snprintf(
          buf, sizeof buf,
          "action %d push from (%.4f, %.4f) towards %.1f deg, %.3f m: %s moved %s%s%s, %.2f s simulated in %.0f ms",
          step, v[0], v[1], v[2], v[3],
          r.status == sim_hil::ActionStatus::kBlockedOnDescent ? "BLOCKED ON DESCENT," : "done,", Ids(r.moved).c_str(),
          r.left_workspace.empty() ? "" : (" left workspace " + Ids(r.left_workspace)).c_str(),
          r.tipped.empty() ? "" : (" tipped " + Ids(r.tipped)).c_str(), r.sim_time_s, ms);
      line = buf;
      if (!r.blocking.empty()) line += " (blocked by " + Ids(r.blocking) + ")";
      WriteSnapshot(out / (std::to_string(step).insert(0, step < 10 ? "0" : "") + "_push"), world, renderer, "push");
    } else {
      const sim_hil::GraspReport r = world.Grasp({{v[0], v[1]}, v[2] * models::kPi / 180.0});
      if (r.status == sim_hil::ActionStatus::kInvalid) throw CommandError(r.message);
      const double ms = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
      std::snprintf(buf, sizeof buf,
                    "action %d grasp at (%.4f, %.4f) yaw %.1f deg: %s, opening %.1f mm, target lifted %s, "
                    "pad contacts %d/2, moved %s, %.2f s simulated in %.0f ms",
                    step, v[0], v[1], v[2],
                    r.status == sim_hil::ActionStatus::kBlockedOnDescent ? "BLOCKED ON DESCENT"
                    : r.success                                          ? "SUCCESS"
                                                                         : "failed",
                    1000.0 * r.opening_m, r.target_lifted ? "yes" : "no",
                    static_cast<int>(r.contact_left) + static_cast<int>(r.contact_right), Ids(r.moved).c_str(),
                    r.sim_time_s, ms);
      line = buf;
      if (!r.blocking.empty()) line += " (blocked by " + Ids(r.blocking) + ")";
      WriteSnapshot(out / (std::to_string(step).insert(0, step < 10 ? "0" : "") + "_grasp"), world, renderer, "grasp");
    }
    std::printf("%s\n", line.c_str());
  }
}

}  // namespace

void RegisterSim(CLI::App& app) {
  auto opt = std::make_shared<SimOptions>();
  CLI::App* sub = app.add_subcommand("sim",
                                     "Load a scene into the reference world (Bullet), run pushes and grasps, "
                                     "and write rgb.png, depth.png, heightmap.png and poses.json per stage");
  sub->add_option("--scenario", opt->scenario, "Scene file (published format: shape r g b x y z roll pitch yaw)")
      ->required()
      ->check(CLI::ExistingFile);
  sub->add_option("--out", opt->out, "Output folder (one subfolder per stage)")->required();
  sub->add_option("--seed", opt->seed, "Perturb start poses by N(0, 1 mm) / N(0, 1 deg) with this seed");
  sub->add_flag("--depth-noise", opt->depth_noise, "Add the D435-like depth noise and holes");
  AddCollisionMarginOption(sub, &opt->collision_margin_mm);
  sub->add_option("--push",
                  "Push X,Y,DIR_DEG,LEN_M: closed gripper from (X, Y) towards DIR_DEG for LEN_M metres "
                  "(repeatable; actions run in the order given)")
      ->expected(1)
      ->multi_option_policy(CLI::MultiOptionPolicy::TakeAll);
  sub->add_option("--grasp", "Grasp X,Y,YAW_DEG: pads centred at (X, Y), closing axis at YAW_DEG (repeatable)")
      ->expected(1)
      ->multi_option_policy(CLI::MultiOptionPolicy::TakeAll);
  sub->callback([opt, sub]() { RunSim(*opt, *sub); });
}

}  // namespace foresight::apps
