#include "foresight/sim_hil/ground_truth.hpp"

namespace foresight::sim_hil {
namespace {

constexpr double kRestingGap_m = 0.005;

models::PlanarWorld Build(const Scenario& scenario, const std::vector<Eigen::Vector3d>& p_W,
                          const std::vector<Eigen::Matrix3d>& R_WB, const std::vector<std::uint8_t>& removed,
                          const models::Workspace& workspace, double collision_margin_m) {
  models::PlanarWorld obs;
  obs.scene.workspace = workspace;
  obs.scene.target = 0;
  const int n = static_cast<int>(scenario.objects.size());
  obs.state.num_objects = n;
  std::vector<double> bottom_z(static_cast<std::size_t>(n));
  for (int i = 0; i < n; ++i) {
    const auto k = static_cast<std::size_t>(i);
    double yaw = 0.0;
    obs.scene.objects.push_back(models::WithCollisionMargin(
        models::MakeObjectModel(scenario.objects[k].shape, R_WB[k], &yaw), collision_margin_m));
    obs.state.pose(i) = {p_W[k].x(), p_W[k].y(), yaw};
    bottom_z[k] = p_W[k].z() - 0.5 * obs.scene.objects[k].height_m;
    if (!removed.empty() && removed[k]) obs.state.flags[k] |= models::kRemoved;
    if (!workspace.Contains(p_W[k].head<2>())) obs.state.flags[k] |= models::kOutOfWorkspace;
  }
  // A raised object rests on the highest lower object under its centre.
  for (int i = 0; i < n; ++i) {
    const auto k = static_cast<std::size_t>(i);
    if (bottom_z[k] < kRestingGap_m) continue;
    double best_top = -1.0;
    for (int j = 0; j < n; ++j) {
      if (j == i) continue;
      const double top =
          p_W[static_cast<std::size_t>(j)].z() + 0.5 * obs.scene.objects[static_cast<std::size_t>(j)].height_m;
      if (top > best_top && bottom_z[static_cast<std::size_t>(j)] < bottom_z[k] &&
          models::WorldFootprint(obs.scene, obs.state, j).Contains(p_W[k].head<2>())) {
        best_top = top;
        obs.scene.objects[k].resting_on = j;
      }
    }
  }
  return obs;
}

}  // namespace

models::PlanarWorld ObservePlanar(const ReferenceWorld& world) {
  const WorldState s = world.Save();
  std::vector<Eigen::Vector3d> p;
  std::vector<Eigen::Matrix3d> R;
  for (const BodyState& b : s.objects) {
    p.push_back(b.p_W);
    R.push_back(b.R_WB);
  }
  return Build(world.scenario(), p, R, s.removed, world.config().workspace, world.config().collision_margin_m);
}

models::PlanarWorld PlanarFromScenario(const Scenario& scenario, const models::Workspace& workspace,
                                       double collision_margin_m) {
  std::vector<Eigen::Vector3d> p;
  std::vector<Eigen::Matrix3d> R;
  for (const SceneObject& o : scenario.objects) {
    p.push_back(o.p_W);
    R.push_back(QuaternionFromRpy(o.rpy_rad).toRotationMatrix());
  }
  return Build(scenario, p, R, {}, workspace, collision_margin_m);
}

}  // namespace foresight::sim_hil
