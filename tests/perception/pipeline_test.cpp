#include "foresight/perception/pipeline.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <limits>
#include <string>
#include <vector>

#include "alloc_counter.hpp"
#include "foresight/sim_hil/ground_truth.hpp"
#include "foresight/sim_hil/reference_world.hpp"
#include "foresight/sim_hil/scene_view.hpp"
#include "foresight/sim_hil/suites.hpp"
#include "frames.hpp"
#include "perceiver.hpp"

namespace foresight::perception {
namespace {

using models::ShapeClass;

using test::Perceiver;

std::filesystem::path Scene(const char* suite, const char* name) {
  for (const auto& f : sim_hil::SuiteFiles(suite)) {
    if (f.filename() == name) return f;
  }
  return {};
}

// Three blocks around the workspace centre, the blue one the target.
std::vector<sim_hil::RenderBody> ThreeBlocks() {
  return {test::Block(ShapeClass::kCube, 0.50, 0.0, 0.3, test::kBlue),
          test::Block(ShapeClass::kRect, 0.56, 0.02, -0.2, test::kOrange),
          test::Block(ShapeClass::kTriangle, 0.44, -0.05, 1.0, test::kGreen)};
}

TEST(PerceptionPipeline, RecoversAPublishedSceneWithItsTarget) {
  const sim_hil::ReferenceWorld world(sim_hil::LoadScenario(Scene("vft-hard", "test01.txt")));
  const models::PlanarWorld truth = sim_hil::ObservePlanar(world);
  sim_hil::CameraConfig camera;
  camera.noise.enabled = true;
  camera.noise.seed = 4;
  sim_hil::SceneRenderer renderer(camera);
  const sim_hil::RgbdFrame frame = renderer.RenderRgbd(sim_hil::RenderBodies(world));
  Perceiver p;
  const Observation& obs = p.Run(test::Input(frame));
  EXPECT_EQ(obs.status, FrameStatus::kOk) << p.message();
  ASSERT_EQ(obs.num_objects, truth.state.num_objects);
  ASSERT_EQ(obs.target_status, TargetStatus::kFound);
  // The target (line 1 of the scene) is the blue half-cube at its pose.
  const models::Pose2& target = obs.world.state.pose(obs.world.scene.target);
  EXPECT_EQ(obs.world.scene.objects[static_cast<std::size_t>(obs.world.scene.target)].shape_class,
            ShapeClass::kHalfCube);
  EXPECT_NEAR(target.x_m, truth.state.pose(0).x_m, 0.002);
  EXPECT_NEAR(target.y_m, truth.state.pose(0).y_m, 0.002);
  EXPECT_LT(models::SymmetricAngleDistance(target.yaw_rad, truth.state.pose(0).yaw_rad, 2), 0.035);
  EXPECT_EQ(obs.world.scene.workspace.x_min_m, 0.276);
}

TEST(PerceptionPipeline, HolesAndNoiseCreateNoPhantomObjects) {
  // An empty table: D435 noise plus 5% random holes.
  sim_hil::CameraConfig camera;
  camera.noise.enabled = true;
  camera.noise.random_dropout_probability = 0.05;
  Perceiver p;
  for (std::uint64_t seed = 0; seed < 4; ++seed) {
    camera.noise.seed = seed;
    sim_hil::SceneRenderer renderer(camera);
    const sim_hil::RgbdFrame empty = renderer.RenderRgbd({});
    EXPECT_EQ(p.Run(test::Input(empty)).num_objects, 0) << seed;
    EXPECT_EQ(p.obs.status, FrameStatus::kOk) << p.message();
    const sim_hil::RgbdFrame three = renderer.RenderRgbd(ThreeBlocks());
    EXPECT_EQ(p.Run(test::Input(three)).num_objects, 3) << seed;
  }
}

TEST(PerceptionPipeline, FindsTheTargetByColourOrByTrack) {
  const sim_hil::RgbdFrame frame = test::Render(ThreeBlocks(), true, 2);
  Perceiver p;
  const Observation& obs = p.Run(test::Input(frame));
  ASSERT_EQ(obs.target_status, TargetStatus::kFound);
  const int t = obs.world.scene.target;
  EXPECT_NEAR(obs.world.state.pose(t).x_m, 0.50, 0.002);
  EXPECT_GT(obs.objects[static_cast<std::size_t>(t)].target_score, 0.9);
  // Another colour range makes the orange rect the target.
  PerceptionConfig orange;
  orange.target.colour = {20.0, 40.0, 0.5, 1.0, 0.3, 1.0};
  Perceiver q(orange);
  const Observation& o2 = q.Run(test::Input(frame));
  ASSERT_EQ(o2.target_status, TargetStatus::kFound);
  EXPECT_EQ(o2.world.scene.objects[static_cast<std::size_t>(o2.world.scene.target)].shape_class, ShapeClass::kRect);
  // By track: the triangle's track id from the first frame names it in the next.
  int triangle_track = -1;
  for (int i = 0; i < obs.num_objects; ++i) {
    if (obs.objects[static_cast<std::size_t>(i)].fit.shape_class == ShapeClass::kTriangle) {
      triangle_track = obs.objects[static_cast<std::size_t>(i)].track_id;
    }
  }
  const Observation& o3 =
      p.Run(test::Input(test::Render(ThreeBlocks(), true, 3)), TargetRequest::ByTrack(triangle_track));
  ASSERT_EQ(o3.target_status, TargetStatus::kFound);
  EXPECT_EQ(o3.world.scene.objects[static_cast<std::size_t>(o3.world.scene.target)].shape_class, ShapeClass::kTriangle);
  p.Run(test::Input(frame), TargetRequest::ByTrack(99));
  EXPECT_EQ(p.obs.target_status, TargetStatus::kNotFound);
  EXPECT_EQ(p.obs.world.scene.target, -1);
  EXPECT_EQ(p.message(), "target: track 99 is not in this frame");
}

TEST(PerceptionPipeline, SaysExplicitlyWhenNoTargetIsVisible) {
  std::vector<sim_hil::RenderBody> bodies = ThreeBlocks();
  bodies.erase(bodies.begin());  // no blue block
  Perceiver p;
  const Observation& obs = p.Run(test::Input(test::Render(bodies, true, 1)));
  EXPECT_EQ(obs.status, FrameStatus::kOk);
  EXPECT_EQ(obs.num_objects, 2);
  EXPECT_EQ(obs.target_status, TargetStatus::kNotFound);
  EXPECT_EQ(obs.world.scene.target, -1);
  EXPECT_EQ(p.message(), "target: not found (no object has 50% of its cells in the target colour range; best 0%)");
}

TEST(PerceptionPipeline, NeverGuessesBetweenTwoTargetColouredObjects) {
  std::vector<sim_hil::RenderBody> bodies = ThreeBlocks();
  bodies[1].rgb = test::kBlue;
  Perceiver p;
  const Observation& obs = p.Run(test::Input(test::Render(bodies, true, 1)));
  EXPECT_EQ(obs.num_objects, 3);
  EXPECT_EQ(obs.target_status, TargetStatus::kAmbiguous);
  EXPECT_EQ(obs.world.scene.target, -1);
  EXPECT_EQ(p.message(), "target: ambiguous (2 objects are in the target colour range); none chosen");
}

TEST(PerceptionPipeline, EveryKindOfBadInputGetsItsClearError) {
  const sim_hil::RgbdFrame frame = test::Render(ThreeBlocks());
  Perceiver p;
  auto expect_invalid = [&](const RgbdInput& in, const std::string& message) {
    const Observation& obs = p.Run(in);
    EXPECT_EQ(obs.status, FrameStatus::kInvalidInput) << message;
    EXPECT_EQ(p.message(), message);
    EXPECT_EQ(obs.num_objects, 0);
    EXPECT_EQ(obs.world.scene.objects.size(), 0u);
    EXPECT_EQ(obs.world.scene.target, -1);
    EXPECT_EQ(obs.target_status, TargetStatus::kNotFound);
  };
  RgbdInput in = test::Input(frame);
  in.depth = cv::Mat();
  expect_invalid(in, "depth: image is empty (missing frame)");
  in = test::Input(frame);
  in.depth = cv::Mat(480, 640, CV_64FC1, cv::Scalar(0.8));
  expect_invalid(in, "depth: type is 64FC1, expected 16UC1 (Z16 counts) or 32FC1 (metres)");
  in = test::Input(frame);
  in.depth = frame.depth(cv::Rect(0, 0, 320, 240));
  expect_invalid(in, "depth: size is 320x240, expected 640x480 (configured camera)");
  in = test::Input(frame);
  in.rgb = cv::Mat(480, 640, CV_8UC1);
  expect_invalid(in, "rgb: type is 8UC1, expected 8UC3 (R, G, B)");
  in = test::Input(frame);
  in.camera.fx_px = std::numeric_limits<double>::quiet_NaN();
  expect_invalid(in, "camera: fx_px is nan, expected a finite value > 0");
  in = test::Input(frame);
  in.camera.X_WC.translation().z() = std::numeric_limits<double>::infinity();
  expect_invalid(in, "camera: X_WC is not a finite rigid transform (NaN or inf)");
  in = test::Input(frame);
  in.camera.X_WC.linear() = Eigen::Matrix3d::Identity();  // looking up, away from the table
  expect_invalid(in, "camera: the workspace is not in view of X_WC");
  in = test::Input(frame);
  in.depth = cv::Mat(480, 640, CV_16UC1, cv::Scalar(0));
  expect_invalid(in, "depth: no valid pixel sees the workspace (all are 0, NaN or inf)");
  in.depth = cv::Mat(480, 640, CV_32FC1, cv::Scalar(std::numeric_limits<float>::quiet_NaN()));
  expect_invalid(in, "depth: no valid pixel sees the workspace (all are 0, NaN or inf)");
  in = test::Input(frame);
  in.depth = cv::Mat(480, 640, CV_16UC1, cv::Scalar(100));  // something 10 cm in front of the lens
  expect_invalid(in, "depth: no point lies over the workspace between z -0.02 and 0.15 m (the view is blocked)");
  // The context is unharmed: the next good frame is perceived in full.
  EXPECT_EQ(p.Run(test::Input(frame)).num_objects, 3);
  EXPECT_EQ(p.obs.status, FrameStatus::kOk);
}

TEST(PerceptionPipeline, NanDepthPixelsAreHolesNotErrors) {
  const sim_hil::RgbdFrame frame = test::Render(ThreeBlocks(), true, 6);
  cv::Mat metres;
  frame.depth.convertTo(metres, CV_32FC1, 0.001);
  for (int v = 0; v < metres.rows; v += 3) {
    for (int u = v % 7; u < metres.cols; u += 7) metres.at<float>(v, u) = std::numeric_limits<float>::quiet_NaN();
  }
  metres.at<float>(240, 320) = std::numeric_limits<float>::infinity();
  RgbdInput in = test::Input(frame);
  in.depth = metres;
  in.camera.depth_unit_m = 1.0;
  Perceiver p;
  const Observation& obs = p.Run(in);
  EXPECT_EQ(obs.status, FrameStatus::kOk) << p.message();
  EXPECT_EQ(obs.num_objects, 3);
  EXPECT_EQ(obs.target_status, TargetStatus::kFound);
}

TEST(PerceptionPipeline, AMissingColourImageDegradesButStillFindsObjects) {
  RgbdInput in = test::Input(test::Render(ThreeBlocks(), true, 8));
  in.rgb = cv::Mat();
  Perceiver p;
  const Observation& obs = p.Run(in);
  EXPECT_EQ(obs.status, FrameStatus::kDegraded);
  EXPECT_EQ(p.message(), "rgb: image is empty; segmented by depth alone, no target by colour");
  EXPECT_EQ(obs.num_objects, 3);
  EXPECT_EQ(obs.target_status, TargetStatus::kNotFound);
  EXPECT_EQ(obs.world.scene.target, -1);
}

TEST(PerceptionPipeline, APartialFrameIsDegradedAndLowersConfidence) {
  // The lower half of the depth image is missing: the rect (y = 0.02) straddles the edge.
  sim_hil::RgbdFrame frame = test::Render(ThreeBlocks(), true, 9);
  const RgbdInput full = test::Input(frame);
  Perceiver whole;
  whole.Run(full);
  double full_confidence = 0.0;
  for (int i = 0; i < whole.obs.num_objects; ++i)
    full_confidence += whole.obs.objects[static_cast<std::size_t>(i)].confidence;
  cv::Mat cut = frame.depth.clone();
  cut(cv::Rect(0, 226, 640, 254)).setTo(0);
  RgbdInput in = full;
  in.depth = cut;
  Perceiver p;
  const Observation& obs = p.Run(in);
  ASSERT_EQ(obs.status, FrameStatus::kDegraded);
  char expected[200];
  std::snprintf(expected, sizeof expected,
                "depth: %.0f%% of the pixels viewing the workspace have no measurement (0, NaN or inf); objects there "
                "may be missing",
                100.0 * p.context.cloud.invalid_pixels / p.context.cloud.roi_pixels);
  EXPECT_EQ(p.message(), expected);
  EXPECT_GT(100.0 * p.context.cloud.invalid_pixels / p.context.cloud.roi_pixels, 30.0);
  double confidence = 0.0;
  bool some_truncated = false;
  for (int i = 0; i < obs.num_objects; ++i) {
    confidence += obs.objects[static_cast<std::size_t>(i)].confidence;
    some_truncated = some_truncated || obs.objects[static_cast<std::size_t>(i)].fit.truncated;
  }
  EXPECT_TRUE(some_truncated);
  EXPECT_LT(confidence, 0.7 * full_confidence);
}

TEST(PerceptionPipeline, KeepsIdentitiesAcrossFramesWhenAnObjectIsPushed) {
  Perceiver p;
  std::vector<sim_hil::RenderBody> bodies = ThreeBlocks();
  const Observation& first = p.Run(test::Input(test::Render(bodies, true, 1)));
  ASSERT_EQ(first.num_objects, 3);
  std::array<std::pair<ShapeClass, int>, 3> ids{};
  for (int i = 0; i < 3; ++i) {
    const ObjectEstimate& o = first.objects[static_cast<std::size_t>(i)];
    ids[static_cast<std::size_t>(i)] = {o.fit.shape_class, o.track_id};
  }
  bodies[1].X_WB.translation().x() += 0.08;  // the rect pushed 8 cm
  bodies[1].X_WB.linear() = Eigen::AngleAxisd(0.5, Eigen::Vector3d::UnitZ()).toRotationMatrix();
  const Observation& second = p.Run(test::Input(test::Render(bodies, true, 2)));
  ASSERT_EQ(second.num_objects, 3);
  for (int i = 0; i < 3; ++i) {
    const ObjectEstimate& o = second.objects[static_cast<std::size_t>(i)];
    for (const auto& [shape, id] : ids) {
      if (o.fit.shape_class == shape) {
        EXPECT_EQ(o.track_id, id);
      }
    }
  }
}

TEST(PerceptionPipeline, MarksAnObjectLyingOnTheTargetAsRestingOnIt) {
  // testo09: a cylinder lies in the notch of the (rolled) concave target and cuts it in two in
  // the view; the two blue halves are one target, the cylinder rests on it.
  const sim_hil::ReferenceWorld world(sim_hil::LoadScenario(Scene("vft-simple", "testo09.txt")));
  sim_hil::SceneRenderer renderer;
  Perceiver p;
  const Observation& obs = p.Run(test::Input(renderer.RenderRgbd(sim_hil::RenderBodies(world))));
  ASSERT_EQ(obs.num_objects, world.num_objects());
  ASSERT_EQ(obs.target_status, TargetStatus::kFound) << p.message();
  int resting = 0;
  for (const models::ObjectModel& m : obs.world.scene.objects)
    resting += m.resting_on == obs.world.scene.target ? 1 : 0;
  EXPECT_EQ(resting, 1);
}

TEST(PerceptionPipeline, AllocatesNothingPerFrameAfterWarmUp) {
  // Frames that exercise every path: splits (same-coloured blocks touching), the occlusion
  // merge (testo09), degraded and invalid input.
  const sim_hil::ReferenceWorld world(sim_hil::LoadScenario(Scene("vft-simple", "testo09.txt")));
  sim_hil::CameraConfig camera;
  camera.noise.enabled = true;
  sim_hil::SceneRenderer renderer(camera);
  std::vector<sim_hil::RenderBody> same_colour = {
      test::Block(ShapeClass::kRect, 0.455, 0.0, 0.5 * models::kPi, test::kYellow),
      test::Block(ShapeClass::kCube, 0.524, 0.0, 0.0, test::kYellow),
      test::Block(ShapeClass::kCylinder, 0.45, 0.06, 0.0, test::kGreen),
      test::Block(ShapeClass::kCylinder, 0.4945, 0.06, 0.0, test::kGreen)};
  const std::vector<RgbdInput> frames = {test::Input(renderer.RenderRgbd(sim_hil::RenderBodies(world))),
                                         test::Input(renderer.RenderRgbd(same_colour)),
                                         test::Input(test::Render(ThreeBlocks(), true, 3))};
  RgbdInput no_colour = frames[2];
  no_colour.rgb = cv::Mat();
  RgbdInput bad = frames[2];
  bad.depth = cv::Mat();
  Perceiver p;
  for (const RgbdInput& f : frames) p.Run(f);  // warm-up
  const testing::AllocationGuard guard;
  for (const RgbdInput& f : frames) p.Run(f);
  p.Run(no_colour);
  p.Run(bad);
  p.Run(frames[1], TargetRequest::ByTrack(3));
  EXPECT_EQ(guard.count(), 0u);
  EXPECT_EQ(p.obs.num_objects, 4) << "the split path ran";
}

TEST(PerceptionPipeline, RejectsABadConfigurationNamingTheField) {
  PerceptionConfig c;
  c.grid.resolution_m = 0.0;
  try {
    [[maybe_unused]] const PerceptionPipeline pipeline{c};
    FAIL();
  } catch (const std::invalid_argument& e) {
    EXPECT_STREQ(e.what(), "perception config: grid.resolution_m is 0, expected a finite value > 0");
  }
  c = {};
  c.camera.fx_px = -1.0;
  try {
    [[maybe_unused]] const PerceptionPipeline pipeline{c};
    FAIL();
  } catch (const std::invalid_argument& e) {
    EXPECT_STREQ(e.what(), "perception config: camera: fx_px is -1, expected a finite value > 0");
  }
}

TEST(PerceptionObserver, IsAnObservationSourceOfPlanarWorlds) {
  PerceptionObserver observer;
  const Observation& obs = observer.Observe(test::Input(test::Render(ThreeBlocks())));
  EXPECT_EQ(obs.world.state.num_objects, 3);
  EXPECT_EQ(obs.world.scene.objects.size(), 3u);
  EXPECT_GE(obs.world.scene.target, 0);
  EXPECT_EQ(&observer.last(), &obs);
  observer.ForgetTracks();
  EXPECT_EQ(observer.Observe(test::Input(test::Render(ThreeBlocks()))).objects[0].track_id, 0) << "ids start again";
}

}  // namespace
}  // namespace foresight::perception
