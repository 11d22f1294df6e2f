#include "foresight/sim_hil/scene_view.hpp"

namespace foresight::sim_hil {

std::vector<RenderBody> RenderBodies(const Scenario& scenario, const std::vector<ObjectPose>& poses,
                                     const std::vector<std::uint8_t>& removed, std::span<const PadPose> pads,
                                     const BlockMeshes* meshes) {
  std::vector<RenderBody> bodies;
  for (std::size_t i = 0; i < scenario.objects.size() && i < poses.size(); ++i) {
    if (i < removed.size() && removed[i]) continue;
    const models::ShapeDef& def = models::GetShape(scenario.objects[i].shape);
    RenderBody b;
    b.cross_section_B = def.cross_section_B;
    b.height_m = def.height_m;
    b.X_WB.translation() = poses[i].p_W;
    b.X_WB.linear() = poses[i].q_WB.toRotationMatrix();
    b.rgb = scenario.objects[i].rgb;
    if (meshes != nullptr) b.mesh = &meshes->Of(scenario.objects[i].shape);
    bodies.push_back(b);
  }
  for (const PadPose& pad : pads) {
    Eigen::Isometry3d X = Eigen::Isometry3d::Identity();
    X.translation() = pad.p_W;
    X.linear() = pad.q_WB.toRotationMatrix();
    bodies.push_back(BoxBody(kFingerPadHalfExtents_m, X, Eigen::Vector3d(0.25, 0.25, 0.28)));
  }
  return bodies;
}

std::vector<RenderBody> RenderBodies(const ReferenceWorld& world, const BlockMeshes* meshes) {
  return RenderBodies(world.scenario(), world.Poses(), world.Save().removed, {}, meshes);
}

}  // namespace foresight::sim_hil
