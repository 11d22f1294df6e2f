#include "foresight/sim_hil/rgbd_camera.hpp"

#include "foresight/models/random.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <atomic>
#include <cmath>
#include <numeric>
#include <thread>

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

// The depth noise model written plainly, per pixel in row-major order with libm: the definition
// that the renderer's faster evaluation must reproduce bit for bit.
cv::Mat ReferenceNoise(const cv::Mat& clean, const CameraConfig& camera) {
  const DepthNoise& noise = camera.noise;
  const double unit = camera.model.depth_unit_m;
  models::RandomStream rng(models::HashKeys(noise.seed, 0xde97));
  const auto jump = static_cast<int>(std::round(noise.edge_jump_m / unit));
  cv::Mat out(clean.size(), CV_16UC1);
  for (int y = 0; y < clean.rows; ++y) {
    for (int x = 0; x < clean.cols; ++x) {
      const int v = clean.at<std::uint16_t>(y, x);
      bool edge = false;
      for (const auto& [dx, dy] : {std::pair{1, 0}, std::pair{-1, 0}, std::pair{0, 1}, std::pair{0, -1}}) {
        const int xx = x + dx, yy = y + dy;
        if (xx >= 0 && yy >= 0 && xx < clean.cols && yy < clean.rows &&
            std::abs(clean.at<std::uint16_t>(yy, xx) - v) > jump) {
          edge = true;
        }
      }
      const double u_edge = rng.Uniform(), u_hole = rng.Uniform(), n = rng.Normal();
      if ((edge && u_edge < noise.edge_dropout_probability) || u_hole < noise.random_dropout_probability || v == 0) {
        out.at<std::uint16_t>(y, x) = 0;
        continue;
      }
      const double z = v * unit;
      const double sigma = noise.sigma_base_m + noise.sigma_quadratic_per_m * z * z;
      out.at<std::uint16_t>(y, x) =
          static_cast<std::uint16_t>(std::clamp(std::round((z + sigma * n) / unit), 1.0, 65535.0));
    }
  }
  return out;
}

TEST(SceneRenderer, NoiseMatchesTheModelExactly) {
  const std::vector<RenderBody> bodies = {Cube(0.5, 0.0, 0.2), Cube(0.56, -0.08, 1.1), Cube(0.42, 0.1, 0.5)};
  for (const std::uint64_t seed : {1u, 7u, 12345u}) {
    CameraConfig camera;
    const RgbdFrame clean = SceneRenderer(camera).RenderRgbd(bodies);
    camera.noise.enabled = true;
    camera.noise.seed = seed;
    const RgbdFrame noisy = SceneRenderer(camera).RenderRgbd(bodies);
    EXPECT_EQ(cv::countNonZero(noisy.depth != ReferenceNoise(clean.depth, camera)), 0) << "seed " << seed;
  }
}

TEST(SceneRenderer, BandsOnTwoThreadsInAnyOrderMakeTheSameFrame) {
  CameraConfig camera;
  camera.noise.enabled = true;
  camera.noise.seed = 5;
  const std::vector<RenderBody> bodies = {Cube(0.5, 0.0, 0.2), Cube(0.6, 0.05, 0.9)};
  const RgbdFrame whole = SceneRenderer(camera).RenderRgbd(bodies);

  SceneRenderer renderer(camera);
  RgbdFrame banded;
  renderer.BeginRgbd(bodies, &banded);
  const int bands = renderer.bands();
  std::vector<int> order(static_cast<std::size_t>(bands));
  std::iota(order.rbegin(), order.rend(), 0);  // last band first
  std::atomic<int> next{0}, rastered{0};
  auto work = [&] {
    for (int task; (task = next.fetch_add(1)) < 2 * bands;) {
      if (task < bands) {
        renderer.RasterBand(order[static_cast<std::size_t>(task)], &banded);
        rastered.fetch_add(1);
      } else {
        while (rastered.load() < bands) std::this_thread::yield();
        renderer.NoiseBand(task - bands, &banded);
      }
    }
  };
  std::thread other(work);
  work();
  other.join();
  EXPECT_EQ(cv::countNonZero(banded.depth != whole.depth), 0);
  cv::Mat rgb_diff;
  cv::compare(banded.rgb.reshape(1), whole.rgb.reshape(1), rgb_diff, cv::CMP_NE);
  EXPECT_EQ(cv::countNonZero(rgb_diff), 0);

  // Rendering into the same frame again reuses its buffers and gives the same images.
  const std::uint16_t* depth_data = banded.depth.ptr<std::uint16_t>();
  renderer.RenderRgbd(bodies, &banded);
  EXPECT_EQ(banded.depth.ptr<std::uint16_t>(), depth_data);
  EXPECT_EQ(cv::countNonZero(banded.depth != whole.depth), 0);
}

}  // namespace
}  // namespace foresight::sim_hil
