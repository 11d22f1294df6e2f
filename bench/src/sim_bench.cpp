#include "foresight/bench/sim_bench.hpp"

#include "foresight/bench/stats.hpp"
#include "foresight/sim_hil/reference_world.hpp"
#include "foresight/sim_hil/suites.hpp"

#include <chrono>
#include <cmath>
#include <cstdio>

namespace foresight::bench {
namespace {

// A push aimed at the target's centre from `direction`, its start backed off in 5 mm steps
// until the closed gripper can descend without touching anything.
std::optional<models::Push> AimedPush(const sim_hil::ReferenceWorld& world, double direction_rad, double length_m) {
  const Eigen::Vector2d target = world.Pose(world.target_index()).p_W.head<2>();
  const Eigen::Vector2d d(std::cos(direction_rad), std::sin(direction_rad));
  for (int step = 0; step < 34; ++step) {  // 30 to 195 mm behind the target, 5 mm apart
    const double back = 0.03 + 0.005 * step;
    models::Push cmd{target - back * d, direction_rad, length_m, 0.01};
    if (!world.config().workspace.Contains(cmd.start_W)) return std::nullopt;
    if (world.PushDescentBlockers(cmd).empty()) return cmd;
  }
  return std::nullopt;
}

}  // namespace

nlohmann::json RunSimBench(const SimBenchOptions& opt) {
  std::vector<double> push_ms, spread_pos_mm, spread_rot_deg, sim_s;
  int scenes = 0;
  for (const std::filesystem::path& file : sim_hil::SuiteFiles(opt.suite)) {
    const sim_hil::Scenario scenario = sim_hil::LoadScenario(file);
    sim_hil::ReferenceWorld world(scenario);
    const sim_hil::WorldState start = world.Save();
    ++scenes;
    int scene_pushes = 0;
    for (int k = 0; k < opt.pushes_per_scene; ++k) {
      const double dir = (360.0 * k / opt.pushes_per_scene + 45.0 * (scenes % 2)) * models::kRadPerDeg;
      world.Restore(start);
      const std::optional<models::Push> cmd = AimedPush(world, dir, opt.push_length_m);
      if (!cmd) continue;
      // Nominal run, timed.
      const auto t0 = std::chrono::steady_clock::now();
      const sim_hil::ActionReport nominal = world.Push(*cmd);
      push_ms.push_back(std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count());
      sim_s.push_back(nominal.sim_time_s);
      ++scene_pushes;
      // Ensemble with start poses perturbed: the spread of each moved object's final pose.
      std::vector<std::vector<sim_hil::ObjectPose>> finals;
      for (int r = 0; r < opt.ensemble_runs; ++r) {
        world.Restore(start);
        world.PerturbPoses({static_cast<std::uint64_t>(1000 * scenes + 10 * k + r), opt.perturb_position_m,
                            opt.perturb_yaw_deg * models::kRadPerDeg});
        const auto t1 = std::chrono::steady_clock::now();
        finals.push_back(world.Push(*cmd).final_poses);
        push_ms.push_back(std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t1).count());
      }
      for (int obj : nominal.moved) {
        const int order = models::GetShape(scenario.objects[static_cast<std::size_t>(obj)].shape).symmetry_order;
        Eigen::Vector2d mean = Eigen::Vector2d::Zero();
        double mean_dyaw = 0.0;
        const double ref_yaw = nominal.final_poses[static_cast<std::size_t>(obj)].yaw_rad;
        auto dyaw = [&](const sim_hil::ObjectPose& p) {
          return order == 0 ? 0.0 : std::remainder(p.yaw_rad - ref_yaw, 2.0 * models::kPi / order);
        };
        for (const auto& f : finals) {
          mean += f[static_cast<std::size_t>(obj)].p_W.head<2>();
          mean_dyaw += dyaw(f[static_cast<std::size_t>(obj)]);
        }
        mean /= static_cast<double>(finals.size());
        mean_dyaw /= static_cast<double>(finals.size());
        double pos = 0.0, rot = 0.0;
        for (const auto& f : finals) {
          pos += (f[static_cast<std::size_t>(obj)].p_W.head<2>() - mean).norm();
          rot += std::abs(dyaw(f[static_cast<std::size_t>(obj)]) - mean_dyaw);
        }
        spread_pos_mm.push_back(1000.0 * pos / static_cast<double>(finals.size()));
        spread_rot_deg.push_back(rot / static_cast<double>(finals.size()) / models::kRadPerDeg);
      }
    }
    if (opt.verbose) {
      std::printf("  %-12s %2d objects  %d pushes\n", file.filename().c_str(), world.num_objects(), scene_pushes);
      std::fflush(stdout);
    }
  }
  const sim_hil::WorldConfig config;
  nlohmann::json j = {
      {"suite", opt.suite},
      {"scenes", scenes},
      {"pushes", push_ms.size()},
      {"ensemble_runs", opt.ensemble_runs},
      {"perturbation_mm_deg", {1000.0 * opt.perturb_position_m, opt.perturb_yaw_deg}},
      {"push_length_m", opt.push_length_m},
      {"time_step_s", config.time_step_s},
      {"solver_iterations", config.solver_iterations},
      {"bullet_ms_per_push_median", Median(push_ms)},
      {"bullet_ms_per_push_p90", Percentile(push_ms, 90)},
      {"sim_s_per_push_median", Median(sim_s)},
      {"moved_objects_measured", spread_pos_mm.size()},
      {"noise_floor_pos_mm_mean", Mean(spread_pos_mm)},
      {"noise_floor_pos_mm_median", Median(spread_pos_mm)},
      {"noise_floor_pos_mm_p90", Percentile(spread_pos_mm, 90)},
      {"noise_floor_rot_deg_mean", Mean(spread_rot_deg)},
      {"noise_floor_rot_deg_median", Median(spread_rot_deg)},
      {"noise_floor_rot_deg_p90", Percentile(spread_rot_deg, 90)},
  };
  return j;
}

}  // namespace foresight::bench
