#include "foresight/sim_hil/rgbd_camera.hpp"

#include <gtest/gtest.h>

namespace foresight::sim_hil {
namespace {

RenderBody Cube(double x, double y, double yaw) {
  const models::ShapeDef& cube = models::GetShape(models::ShapeClass::kCube);
  RenderBody b;
  b.cross_section_B = cube.cross_section_B;
  b.height_m = cube.height_m;
  b.X_WB.translation() = Eigen::Vector3d(x, y, 0.5 * cube.height_m);
  b.X_WB.linear() = Eigen::AngleAxisd(yaw, Eigen::Vector3d::UnitZ()).toRotationMatrix();
  b.rgb = {0.2, 0.4, 0.8};
  return b;
}

// Pixel where a world point projects.
cv::Point Project(const CameraConfig& c, const Eigen::Vector3d& p_W) {
  const Eigen::Vector3d p_C = c.model.X_WC.inverse() * p_W;
  return {static_cast<int>(std::lround(c.model.fx_px * p_C.x() / p_C.z() + c.model.cx_px)),
          static_cast<int>(std::lround(c.model.fy_px * p_C.y() / p_C.z() + c.model.cy_px))};
}

TEST(SceneRenderer, DepthOnTopFaceIsItsHeight) {
  SceneRenderer renderer;
  const std::vector<RenderBody> bodies = {Cube(0.55, 0.05, 0.4)};
  const RgbdFrame frame = renderer.RenderRgbd(bodies);
  ASSERT_EQ(frame.depth.type(), CV_16UC1);
  ASSERT_EQ(frame.depth.cols, 640);
  const double camera_height = renderer.camera().model.X_WC.translation().z();
  for (const Eigen::Vector3d& p : {Eigen::Vector3d(0.55, 0.05, 0.045), Eigen::Vector3d(0.56, 0.06, 0.045)}) {
    const cv::Point px = Project(renderer.camera(), p);
    EXPECT_NEAR(frame.depth.at<std::uint16_t>(px) * 0.001, camera_height - 0.045, 0.002);
  }
  // The bare table.
  const cv::Point table = Project(renderer.camera(), Eigen::Vector3d(0.4, -0.1, 0.0));
  EXPECT_NEAR(frame.depth.at<std::uint16_t>(table) * 0.001, camera_height, 0.002);
  // The cube's colour shows on its top face.
  const cv::Vec3b c = frame.rgb.at<cv::Vec3b>(Project(renderer.camera(), Eigen::Vector3d(0.55, 0.05, 0.045)));
  EXPECT_GT(c[2], c[0]);  // blue channel (RGB order) dominates
}

TEST(SceneRenderer, HeightmapAgreesWithPoses) {
  SceneRenderer renderer;
  const std::vector<RenderBody> bodies = {Cube(0.5, -0.1, 0.0), Cube(0.62, 0.1, 0.7)};
  cv::Mat height, colour;
  renderer.RenderHeightmap(bodies, &height, &colour);
  ASSERT_EQ(height.rows, 224);
  ASSERT_EQ(height.cols, 224);
  const models::HeightmapGrid& g = renderer.grid();
  auto at = [&](double x, double y) {
    return height.at<float>(static_cast<int>(std::lround((x - g.workspace.x_min_m) / g.resolution_m)),
                            static_cast<int>(std::lround((y - g.workspace.y_min_m) / g.resolution_m)));
  };
  EXPECT_NEAR(at(0.5, -0.1), 0.045, 1e-6);
  EXPECT_NEAR(at(0.62, 0.1), 0.045, 1e-6);
  EXPECT_NEAR(at(0.4, 0.0), 0.0, 1e-9);
  EXPECT_NEAR(at(0.5 + 0.03, -0.1), 0.0, 1e-9);  // just beyond the cube's face
  // The footprint area in cells matches the cube's.
  const double cells = cv::countNonZero(height > 0.01);
  EXPECT_NEAR(cells * g.resolution_m * g.resolution_m, 2 * 0.045 * 0.045, 0.15 * 2 * 0.045 * 0.045);
}

TEST(SceneRenderer, NoiseIsDeterministicAndMakesHoles) {
  CameraConfig camera;
  camera.noise.enabled = true;
  camera.noise.seed = 3;
  SceneRenderer a(camera), b(camera);
  const std::vector<RenderBody> bodies = {Cube(0.5, 0.0, 0.2)};
  const RgbdFrame fa = a.RenderRgbd(bodies), fb = b.RenderRgbd(bodies);
  EXPECT_EQ(cv::countNonZero(fa.depth != fb.depth), 0);
  const int holes = fa.depth.rows * fa.depth.cols - cv::countNonZero(fa.depth);
  EXPECT_GT(holes, 0.005 * static_cast<double>(fa.depth.total()));
  EXPECT_LT(holes, 0.05 * static_cast<double>(fa.depth.total()));
}

}  // namespace
}  // namespace foresight::sim_hil
