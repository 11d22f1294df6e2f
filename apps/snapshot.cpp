#include "snapshot.hpp"

#include "cli_util.hpp"

#include "foresight/perception/camera_source.hpp"
#include "foresight/sim_hil/scene_view.hpp"

#include <opencv2/imgcodecs.hpp>

namespace foresight::apps {

nlohmann::json PosesJson(const sim_hil::ReferenceWorld& world) {
  nlohmann::json objects = nlohmann::json::array();
  for (int i = 0; i < world.num_objects(); ++i) {
    const sim_hil::ObjectPose p = world.Pose(i);
    const Eigen::Vector3d rpy = p.q_WB.toRotationMatrix().eulerAngles(2, 1, 0);
    objects.push_back(
        {{"index", i},
         {"shape", std::string(models::GetShape(world.scenario().objects[static_cast<std::size_t>(i)].shape).name)},
         {"target", i == world.target_index()},
         {"removed", world.removed(i)},
         {"x", p.p_W.x()},
         {"y", p.p_W.y()},
         {"z", p.p_W.z()},
         {"yaw", p.yaw_rad},
         {"roll", rpy.z()},
         {"pitch", rpy.y()}});
  }
  return {{"frame", "world: robot base, z up; metres, radians"}, {"objects", objects}};
}

void WriteSnapshot(const std::filesystem::path& dir, const sim_hil::ReferenceWorld& world,
                   sim_hil::SceneRenderer& renderer, const std::string& stage) {
  MakeDirectory(dir);
  const std::vector<sim_hil::RenderBody> bodies = sim_hil::RenderBodies(world);
  const sim_hil::RgbdFrame frame = renderer.RenderRgbd(bodies);
  sim_hil::WritePng((dir / "rgb.png").string(), frame.rgb);
  sim_hil::WritePng((dir / "depth.png").string(), sim_hil::FalseColourDepth(frame.depth));
  sim_hil::WritePng((dir / "depth_z16.png").string(), frame.depth);
  cv::Mat height, colour;
  renderer.RenderHeightmap(bodies, &height, &colour);
  sim_hil::WritePng((dir / "heightmap.png").string(), sim_hil::FalseColourHeight(height));
  nlohmann::json poses = PosesJson(world);
  poses["stage"] = stage;
  poses["scenario"] = world.scenario().source;
  WriteJson(dir / "poses.json", poses);
  WriteText(dir / "camera.json", perception::CameraJson(renderer.camera().model));
}

}  // namespace foresight::apps
