#include "foresight/perception/point_cloud.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <limits>

#include "frames.hpp"

namespace foresight::perception {
namespace {

const models::Workspace kWorkspace{};

TEST(PointCloudStage, DeprojectsEachPixelOntoItsWorldPoint) {
  const sim_hil::CameraConfig camera;
  RgbdInput in{cv::Mat(480, 640, CV_16UC1, cv::Scalar(800)), {}, camera.model};  // the table, 0.8 m away
  const PointCloudStage stage(kWorkspace, 640, 480, {});
  PointCloud cloud = stage.AllocateOutput();
  stage.Calc(in, &cloud);
  ASSERT_GT(cloud.size, 0);
  EXPECT_EQ(cloud.invalid_pixels, 0);
  EXPECT_LT(cloud.roi_pixels, 640 * 480) << "only the part of the image that sees the workspace is scanned";
  // Pixel (400, 300): camera-frame ray scaled to z = 0.8, then X_WC (x along image x, y against image y).
  const double x_C = (400 - 319.5) * 0.8 / 615.0, y_C = (300 - 239.5) * 0.8 / 615.0;
  bool found = false;
  for (int i = 0; i < cloud.size; ++i) {
    EXPECT_NEAR(cloud.z_m[static_cast<std::size_t>(i)], 0.0, 1e-5);
    if (cloud.pixel[static_cast<std::size_t>(i)] != 300 * 640 + 400) continue;
    found = true;
    EXPECT_NEAR(cloud.x_m[static_cast<std::size_t>(i)], 0.5 + x_C, 1e-6);
    EXPECT_NEAR(cloud.y_m[static_cast<std::size_t>(i)], -y_C, 1e-6);
  }
  EXPECT_TRUE(found);
  EXPECT_TRUE(cloud.X_WC.isApprox(camera.model.X_WC));
}

TEST(PointCloudStage, CountsZeroNanAndInfAsInvalidAndKeepsTheRest) {
  const sim_hil::CameraConfig camera;
  cv::Mat depth(480, 640, CV_32FC1, cv::Scalar(0.8f));
  depth.at<float>(240, 320) = std::numeric_limits<float>::quiet_NaN();
  depth.at<float>(240, 321) = std::numeric_limits<float>::infinity();
  depth.at<float>(240, 322) = 0.0f;
  depth.at<float>(240, 323) = -0.5f;
  RgbdInput in{depth, {}, camera.model};
  const PointCloudStage stage(kWorkspace, 640, 480, {});
  PointCloud cloud = stage.AllocateOutput();
  stage.Calc(in, &cloud);
  EXPECT_EQ(cloud.invalid_pixels, 4);
  for (int i = 0; i < cloud.size; ++i) EXPECT_TRUE(std::isfinite(cloud.x_m[static_cast<std::size_t>(i)]));
}

TEST(PointCloudStage, DropsPointsOutsideTheWorkspaceVolume) {
  const sim_hil::CameraConfig camera;
  // 0.2 m from the camera: 0.6 m above the table, above z_max.
  RgbdInput in{cv::Mat(480, 640, CV_16UC1, cv::Scalar(200)), {}, camera.model};
  const PointCloudStage stage(kWorkspace, 640, 480, {});
  PointCloud cloud = stage.AllocateOutput();
  stage.Calc(in, &cloud);
  EXPECT_EQ(cloud.size, 0);
  EXPECT_EQ(cloud.invalid_pixels, 0);
}

TEST(PointCloudStage, RejectsAnUnusableConfiguration) {
  EXPECT_THROW(PointCloudStage(kWorkspace, 0, 480, {}), std::invalid_argument);
  try {
    PointCloudStage(kWorkspace, 640, 480, {0.1, 0.05});
    FAIL();
  } catch (const std::invalid_argument& e) {
    EXPECT_STREQ(e.what(), "perception config: point_cloud.z_max_m is 0.05, expected a finite value above z_min_m");
  }
}

}  // namespace
}  // namespace foresight::perception
