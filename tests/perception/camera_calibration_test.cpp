#include "foresight/perception/camera_calibration.hpp"

#include <gtest/gtest.h>

#include <string>
#include <vector>

#include "foresight/bench/camera_calibration_sim.hpp"
#include "frames.hpp"

namespace foresight::perception {
namespace {

std::string ErrorOf(std::span<const Eigen::Vector3d> p_C, std::span<const Eigen::Vector3d> p_W) {
  try {
    FitCameraPose(p_C, p_W);
  } catch (const CalibrationError& e) {
    return e.what();
  }
  return "no error";
}

TEST(FitCameraPose, RecoversAKnownPoseFromExactPoints) {
  Eigen::Isometry3d X_WC = Eigen::Isometry3d::Identity();
  X_WC.linear() = Eigen::AngleAxisd(3.0, Eigen::Vector3d(0.1, 1.0, 0.2).normalized()).toRotationMatrix();
  X_WC.translation() = Eigen::Vector3d(0.5, -0.02, 0.8);
  const std::vector<Eigen::Vector3d> p_W = {{0.4, -0.1, 0.08}, {0.6, -0.1, 0.14}, {0.4, 0.1, 0.14}, {0.6, 0.1, 0.08}};
  std::vector<Eigen::Vector3d> p_C;
  p_C.reserve(p_W.size());
  for (const Eigen::Vector3d& p : p_W) p_C.push_back(X_WC.inverse() * p);
  const CameraPoseFit fit = FitCameraPose(p_C, p_W);
  EXPECT_LT((fit.X_WC.matrix() - X_WC.matrix()).cwiseAbs().maxCoeff(), 1e-9);
  EXPECT_LT(fit.rms_residual_m, 1e-9);
  EXPECT_NEAR(fit.depth_scale, 1.0, 1e-9);
  // Depth 2% short: the scale that fits says so.
  for (Eigen::Vector3d& p : p_C) p *= 0.98;
  EXPECT_NEAR(FitCameraPose(p_C, p_W).depth_scale, 1.0 / 0.98, 1e-9);
}

TEST(FitCameraPose, RefusesTooFewPointsMismatchedCountsAndALine) {
  const std::vector<Eigen::Vector3d> two = {{0.4, 0.0, 0.1}, {0.5, 0.0, 0.1}};
  EXPECT_EQ(ErrorOf(two, two), "camera pose fit: needs at least 3 points, got 2");
  const std::vector<Eigen::Vector3d> line = {{0.4, 0.0, 0.1}, {0.5, 0.0, 0.1}, {0.6, 0.0, 0.1}};
  EXPECT_EQ(ErrorOf(line, two), "camera pose fit: 3 points seen but 2 known");
  EXPECT_EQ(ErrorOf(line, line), "camera pose fit: the known points lie on a line (spread them over the workspace)");
}

TEST(FindMarker, AnEmptyTableHasNoMarkerAndSaysWhichFrame) {
  const sim_hil::RgbdFrame frame = test::Render({}, true, 2);
  try {
    FindMarker(test::Input(frame), "frame 7");
    FAIL() << "found a marker on an empty table";
  } catch (const CalibrationError& e) {
    EXPECT_EQ(std::string(e.what()).rfind("frame 7: no marker in view", 0), 0u) << e.what();
  }
}

// A camera 5 mm and 1 degree off its configured pose is recovered from the marker frames alone.
TEST(CameraCalibration, RecoversADisplacedCameraInSimulation) {
  for (std::uint64_t seed = 1; seed <= 3; ++seed) {
    bench::SimCalibrationOptions options;
    options.seed = seed;
    const bench::SimCalibrationResult r = bench::RunSimulatedCameraCalibration(options);
    EXPECT_NEAR(r.configured_position_error_mm, 5.0, 1e-6);
    EXPECT_NEAR(r.configured_rotation_error_deg, 1.0, 1e-6);
    EXPECT_LT(r.position_error_mm, 2.0) << seed;
    EXPECT_LT(r.rotation_error_deg, 0.2) << seed;
    EXPECT_NEAR(r.fit.depth_scale, 1.0, 0.01) << seed;
  }
}

}  // namespace
}  // namespace foresight::perception
