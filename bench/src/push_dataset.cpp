#include "foresight/bench/push_dataset.hpp"

#include "foresight/sim_hil/ground_truth.hpp"

#include <chrono>
#include <cmath>

namespace foresight::bench {

PushSample RunPushEnsemble(sim_hil::ReferenceWorld& world, const sim_hil::WorldState& start,
                           std::shared_ptr<const models::PlanarWorld> before, const models::Push& push,
                           const EnsembleConfig& config, std::uint64_t seed) {
  PushSample sample;
  sample.before = std::move(before);
  sample.push = push;
  sample.scene_objects = sample.before->state.num_objects;
  for (int r = 0; r < config.runs; ++r) {
    world.Restore(start);
    if (r > 0)
      world.PerturbPoses({seed * 1000 + static_cast<std::uint64_t>(r), config.position_sigma_m, config.yaw_sigma_rad});
    const auto t0 = std::chrono::steady_clock::now();
    const sim_hil::ActionReport report = world.Push(push);
    if (r == 0) {
      sample.bullet_ms = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
      sample.after = world.Save();
    }
    sample.runs.push_back(sim_hil::ObservePlanar(world).state);
    std::uint32_t mask = 0;
    for (int i : report.moved) mask |= 1u << i;
    sample.moved.push_back(mask);
  }
  return sample;
}

EnsembleStats ObjectStats(const PushSample& sample, int object) {
  EnsembleStats s;
  const int order = sample.before->scene.objects[static_cast<std::size_t>(object)].symmetry_order;
  const double ref = sample.runs[0].pose(object).yaw_rad;
  auto dyaw = [&](double yaw) { return order == 0 ? 0.0 : std::remainder(yaw - ref, 2.0 * models::kPi / order); };
  const double n = static_cast<double>(sample.runs.size());
  double mean_d = 0.0;
  for (std::size_t r = 0; r < sample.runs.size(); ++r) {
    s.mean_xy += sample.runs[r].pose(object).Translation();
    mean_d += dyaw(sample.runs[r].pose(object).yaw_rad);
    if (sample.moved[r] & (1u << object)) s.moved_fraction += 1.0;
  }
  s.mean_xy /= n;
  mean_d /= n;
  s.mean_yaw_rad = ref + mean_d;
  for (const models::PlanarState& run : sample.runs) {
    s.spread_pos_m += (run.pose(object).Translation() - s.mean_xy).norm();
    s.spread_rot_rad += std::abs(dyaw(run.pose(object).yaw_rad) - mean_d);
  }
  s.spread_pos_m /= n;
  s.spread_rot_rad /= n;
  s.moved_fraction /= n;
  return s;
}

ObjectError PredictionError(const PushSample& sample, const models::PlanarState& predicted, int object) {
  const EnsembleStats s = ObjectStats(sample, object);
  const int order = sample.before->scene.objects[static_cast<std::size_t>(object)].symmetry_order;
  return {(predicted.pose(object).Translation() - s.mean_xy).norm(),
          models::SymmetricAngleDistance(predicted.pose(object).yaw_rad, s.mean_yaw_rad, order)};
}

}  // namespace foresight::bench
