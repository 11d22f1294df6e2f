#include "foresight/perception/table_plane.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <stdexcept>
#include <string>
#include <vector>

#include "foresight/models/geometry.hpp"
#include "foresight/perception/pipeline.hpp"
#include "frames.hpp"
#include "perceiver.hpp"

namespace foresight::perception {
namespace {

using models::ShapeClass;

// The reference camera with its true pose turned by `tilt_deg` about W's x axis through its own
// centre and moved `down_m` lower: the frame a camera shifted on its mount sees.
sim_hil::RgbdFrame RenderShifted(std::span<const sim_hil::RenderBody> bodies, double tilt_deg, double down_m,
                                 bool noise = true) {
  sim_hil::CameraConfig camera;
  camera.noise.enabled = noise;
  camera.noise.seed = 3;
  Eigen::Isometry3d& X_WC = camera.model.X_WC;
  X_WC.linear() = Eigen::AngleAxisd(tilt_deg * models::kRadPerDeg, Eigen::Vector3d::UnitX()) * X_WC.linear();
  X_WC.translation().z() -= down_m;
  return sim_hil::SceneRenderer(camera).RenderRgbd(bodies);
}

// The frame given to perception with the configured (unshifted) camera.
RgbdInput AsConfigured(const sim_hil::RgbdFrame& frame) {
  RgbdInput input = test::Input(frame);
  input.camera = sim_hil::CameraConfig{}.model;
  return input;
}

std::vector<sim_hil::RenderBody> FourBlocks() {
  return {test::Block(ShapeClass::kCube, 0.50, 0.0, 0.3, test::kBlue),
          test::Block(ShapeClass::kRect, 0.58, 0.06, -0.2, test::kOrange),
          test::Block(ShapeClass::kTriangle, 0.42, -0.07, 1.0, test::kGreen),
          test::Block(ShapeClass::kCylinder, 0.40, 0.10, 0.0, test::kYellow)};
}

TEST(TablePlaneStage, ARightCameraSeesALevelTableAtZeroAndNoWarning) {
  test::Perceiver p;
  const Observation& obs = p.Run(AsConfigured(RenderShifted(FourBlocks(), 0.0, 0.0)));
  ASSERT_TRUE(obs.table.found);
  EXPECT_LT(obs.table.tilt_deg, 0.05);
  EXPECT_LT(std::abs(obs.table.table_height_m), 0.0005);
  EXPECT_FALSE(obs.table.beyond_warning);
  EXPECT_EQ(obs.status, FrameStatus::kOk) << obs.message.view();
}

TEST(TablePlaneStage, MeasuresATiltedCameraWithinATenthOfADegreeAndWarns) {
  for (const double tilt_deg : {0.5, 1.0, 2.0}) {
    test::Perceiver p;
    const Observation& obs = p.Run(AsConfigured(RenderShifted(FourBlocks(), tilt_deg, 0.0)));
    ASSERT_TRUE(obs.table.found) << tilt_deg;
    EXPECT_NEAR(obs.table.tilt_deg, tilt_deg, 0.1);
    EXPECT_TRUE(obs.table.beyond_warning);
    EXPECT_EQ(obs.status, FrameStatus::kDegraded);
    EXPECT_NE(std::string(obs.message.view()).find("camera: the table is seen tilted"), std::string::npos)
        << obs.message.view();
  }
}

TEST(TablePlaneStage, MeasuresACameraMountedLowerThanConfigured) {
  test::Perceiver p;
  const Observation& obs = p.Run(AsConfigured(RenderShifted(FourBlocks(), 0.0, 0.005)));
  ASSERT_TRUE(obs.table.found);
  EXPECT_NEAR(obs.table.table_height_m, 0.005, 0.0005);
  EXPECT_TRUE(obs.table.beyond_warning);
}

// With the correction on, a camera tilted by 2 degrees gives the objects' poses of a right one.
TEST(TablePlaneStage, CorrectionRestoresObjectPosesUnderATiltedCamera) {
  const std::vector<sim_hil::RenderBody> bodies = FourBlocks();
  const sim_hil::RgbdFrame frame = RenderShifted(bodies, 2.0, 0.0);
  PerceptionConfig corrected_config;
  corrected_config.table_plane.correct = true;
  test::Perceiver plain, corrected(corrected_config);
  const auto worst_error_m = [&](const Observation& obs) {
    double worst = 0.0;
    for (const sim_hil::RenderBody& b : bodies) {
      double nearest = 1.0;
      for (int i = 0; i < obs.num_objects; ++i) {
        const models::Pose2& x = obs.world.state.pose(i);
        nearest = std::min(nearest, std::hypot(x.x_m - b.X_WB.translation().x(), x.y_m - b.X_WB.translation().y()));
      }
      worst = std::max(worst, nearest);
    }
    return worst;
  };
  EXPECT_GT(worst_error_m(plain.Run(AsConfigured(frame))), 0.01);  // the tilt passes into the poses
  const Observation& obs = corrected.Run(AsConfigured(frame));
  ASSERT_EQ(obs.num_objects, 4);
  EXPECT_LT(worst_error_m(obs), 0.002);
  EXPECT_NE(std::string(obs.message.view()).find("corrected for this frame"), std::string::npos);
}

// A pack covering most of the table: the level layer of its tops is never taken for the table.
TEST(TablePlaneStage, ThePackedTopsOfBlocksAreNotTheTable) {
  std::vector<sim_hil::RenderBody> pack;
  for (int i = 0; i < 9; ++i) {
    for (int j = 0; j < 9; ++j) {
      pack.push_back(test::Block(ShapeClass::kCube, 0.32 + 0.046 * i, -0.184 + 0.046 * j, 0.0, test::kOrange));
    }
  }
  test::Perceiver p;
  const Observation& obs = p.Run(AsConfigured(RenderShifted(pack, 0.0, 0.0)));
  if (obs.table.found) {
    EXPECT_LT(std::abs(obs.table.table_height_m), 0.002);
  }
}

TEST(TablePlaneStage, TheSameCloudGivesTheSamePlane) {
  const RgbdInput input = AsConfigured(RenderShifted(FourBlocks(), 1.0, 0.002));
  test::Perceiver a, b;
  const TablePlane& pa = a.Run(input).table;
  const TablePlane& pb = b.Run(input).table;
  EXPECT_EQ(pa.normal_W, pb.normal_W);
  EXPECT_EQ(pa.table_height_m, pb.table_height_m);
  EXPECT_EQ(pa.inliers, pb.inliers);
}

TEST(TablePlaneStage, RefusesAnUnusableConfigurationNamingTheField) {
  TablePlaneConfig config;
  config.max_tilt_deg = 90.0;
  try {
    const TablePlaneStage stage(config);
    FAIL() << "accepted max_tilt_deg 90";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("table_plane.max_tilt_deg"), std::string::npos) << e.what();
  }
}

}  // namespace
}  // namespace foresight::perception
