#include "plan_picture.hpp"

#include "foresight/sim_hil/rgbd_camera.hpp"
#include "foresight/sim_hil/scene_view.hpp"

#include <opencv2/imgproc.hpp>

namespace foresight::apps {
namespace {

constexpr int kScale = 3;

cv::Point ToPixel(const models::HeightmapGrid& grid, const models::Vec2& p_W) {
  const double row = (p_W.x() - grid.workspace.x_min_m) / grid.resolution_m;
  const double col = (p_W.y() - grid.workspace.y_min_m) / grid.resolution_m;
  return {static_cast<int>(std::lround(col * kScale)), static_cast<int>(std::lround(row * kScale))};
}

cv::Mat TopDown(const std::vector<sim_hil::RenderBody>& bodies) {
  sim_hil::SceneRenderer renderer;
  cv::Mat height, rgb, big;
  renderer.RenderHeightmap(bodies, &height, &rgb);
  cv::resize(rgb, big, cv::Size(), kScale, kScale, cv::INTER_NEAREST);
  return big;
}

void Caption(cv::Mat& image, const std::string& text) {
  cv::rectangle(image, {0, 0}, {image.cols, 22}, cv::Scalar(255, 255, 255), cv::FILLED);
  cv::putText(image, text, {6, 16}, cv::FONT_HERSHEY_SIMPLEX, 0.45, cv::Scalar(0, 0, 0), 1, cv::LINE_AA);
}

// The open pads (6.35 x 22 mm) of a grasp, opening_m apart.
void DrawPads(cv::Mat& image, const models::HeightmapGrid& grid, const models::Pose2& grasp, double opening_m) {
  const models::Vec2 a(std::cos(grasp.yaw_rad), std::sin(grasp.yaw_rad)), b(-a.y(), a.x());
  for (double side : {1.0, -1.0}) {
    const models::Vec2 c = grasp.Translation() + side * (0.5 * opening_m + 0.003175) * a;
    std::vector<cv::Point> corners;
    for (const auto& [u, v] :
         {std::pair{-1.0, -1.0}, std::pair{1.0, -1.0}, std::pair{1.0, 1.0}, std::pair{-1.0, 1.0}}) {
      corners.push_back(ToPixel(grid, c + u * 0.003175 * a + v * 0.011 * b));
    }
    cv::fillConvexPoly(image, corners, cv::Scalar(40, 40, 200), cv::LINE_AA);
  }
}

}  // namespace

cv::Mat DrawPlan(const sim_hil::ReferenceWorld& world, const anytime_mcts::Plan* plan, const std::string& caption) {
  cv::Mat image = TopDown(sim_hil::RenderBodies(world));
  const models::HeightmapGrid grid;
  if (plan != nullptr && plan->kind == anytime_mcts::Plan::Kind::kPush) {
    for (int i = plan->num_pushes - 1; i >= 0; --i) {
      const models::Push& p = plan->pushes[static_cast<std::size_t>(i)];
      const cv::Scalar colour = i == 0 ? cv::Scalar(220, 30, 30) : cv::Scalar(240, 150, 150);
      cv::arrowedLine(image, ToPixel(grid, p.start_W), ToPixel(grid, p.End()), colour, i == 0 ? 3 : 1, cv::LINE_AA, 0,
                      0.2);
    }
  } else if (plan != nullptr) {
    DrawPads(image, grid, plan->grasp.pose_W, plan->grasp.opening_m);
  }
  Caption(image, caption);
  return image;
}

cv::Mat DrawBodies(const sim_hil::ReferenceWorld& world, const std::vector<sim_hil::ObjectPose>& poses,
                   const std::vector<sim_hil::PadPose>& pads, const std::string& caption) {
  cv::Mat image = TopDown(sim_hil::RenderBodies(world.scenario(), poses, {}, pads));
  Caption(image, caption);
  return image;
}

cv::Mat Strip(const std::vector<cv::Mat>& frames) {
  cv::Mat strip;
  std::vector<cv::Mat> spaced;
  for (const cv::Mat& f : frames) {
    cv::Mat bordered;
    cv::copyMakeBorder(f, bordered, 0, 0, 0, 6, cv::BORDER_CONSTANT, cv::Scalar(255, 255, 255));
    spaced.push_back(bordered);
  }
  if (!spaced.empty()) cv::hconcat(spaced, strip);
  return strip;
}

}  // namespace foresight::apps
