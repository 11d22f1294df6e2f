#include "foresight/sim_hil/reference_world.hpp"

#include "foresight/sim_hil/ground_truth.hpp"
#include "foresight/sim_hil/suites.hpp"

#include <algorithm>

#include <gtest/gtest.h>

#include <cmath>

namespace foresight::sim_hil {
namespace {

using models::ShapeClass;

struct Placed {
  ShapeClass shape;
  double x, y, yaw;
};

// A scene built in code; the first object is the (blue) target.
Scenario MakeScenario(std::initializer_list<Placed> objects) {
  Scenario s;
  s.source = "test";
  int line = 0;
  for (const Placed& p : objects) {
    SceneObject o;
    o.shape = p.shape;
    o.rgb = line == 0 ? kTargetRgb : Eigen::Vector3d(0.9, 0.5, 0.2);
    o.p_W = {p.x, p.y, 0.0235};
    o.rpy_rad = {0, 0, p.yaw};
    o.line = ++line;
    s.objects.push_back(o);
  }
  return s;
}

double UpAngle(const Eigen::Quaterniond& a, const Eigen::Quaterniond& b) {
  return std::acos(std::clamp((a * Eigen::Vector3d::UnitZ()).dot(b * Eigen::Vector3d::UnitZ()), -1.0, 1.0));
}

TEST(ReferenceWorld, EveryPublishedSceneSettlesInPlace) {
  for (const char* suite : {"vft-simple", "vft-hard"}) {
    for (const auto& file : SuiteFiles(suite)) {
      const Scenario scenario = LoadScenario(file);
      const ReferenceWorld world(scenario);
      ASSERT_EQ(world.target_index(), 0);
      EXPECT_LT((scenario.objects[0].rgb - kTargetRgb).norm(), 1e-3) << file;
      for (int i = 0; i < world.num_objects(); ++i) {
        const ObjectPose p = world.Pose(i);
        const SceneObject& o = scenario.objects[static_cast<std::size_t>(i)];
        EXPECT_TRUE(world.config().workspace.Contains(p.p_W.head<2>())) << file << " object " << i;
        EXPECT_LT(UpAngle(p.q_WB, QuaternionFromRpy(o.rpy_rad)), 0.2) << file << " object " << i << " tipped";
        EXPECT_LT((p.p_W.head<2>() - o.p_W.head<2>()).norm(), 0.01) << file << " object " << i << " drifted";
      }
    }
  }
}

TEST(ReferenceWorld, SameSceneSeedAndActionsAreBitIdentical) {
  const Scenario scenario = LoadScenario(SuiteFiles("vft-hard")[0]);
  auto run = [&]() {
    ReferenceWorld world(scenario, {}, Perturbation{7});
    world.Push({{0.40, -0.007}, 0.0, 0.074, 0.01});
    world.Push({{0.506, 0.09}, -models::kPi / 2, 0.06, 0.01});
    return world.Save();
  };
  const WorldState a = run(), b = run();
  ASSERT_EQ(a.objects.size(), b.objects.size());
  for (std::size_t i = 0; i < a.objects.size(); ++i) {
    EXPECT_EQ(a.objects[i].p_W, b.objects[i].p_W) << i;
    EXPECT_EQ(a.objects[i].R_WB, b.objects[i].R_WB) << i;
  }
}

TEST(ReferenceWorld, DifferentSeedsPerturbStartPoses) {
  const Scenario scenario = LoadScenario(SuiteFiles("vft-hard")[0]);
  const ReferenceWorld a(scenario, {}, Perturbation{1}), b(scenario, {}, Perturbation{2});
  EXPECT_NE(a.Pose(0).p_W, b.Pose(0).p_W);
  EXPECT_LT((a.Pose(0).p_W - b.Pose(0).p_W).norm(), 0.01);
}

TEST(ReferenceWorld, RestoreReplaysAnActionExactly) {
  const Scenario scenario = LoadScenario(SuiteFiles("vft-hard")[3]);
  ReferenceWorld world(scenario);
  const WorldState start = world.Save();
  const models::Push push{{0.40, 0.0}, 0.0, 0.1, 0.01};
  world.Push(push);
  const WorldState first = world.Save();
  world.Restore(start);
  for (int i = 0; i < world.num_objects(); ++i)
    EXPECT_EQ(world.Pose(i).p_W, start.objects[static_cast<std::size_t>(i)].p_W);
  world.Push(push);
  const WorldState second = world.Save();
  for (std::size_t i = 0; i < first.objects.size(); ++i) {
    EXPECT_EQ(first.objects[i].p_W, second.objects[i].p_W) << i;
    EXPECT_EQ(first.objects[i].R_WB, second.objects[i].R_WB) << i;
  }
}

TEST(ReferenceWorld, CentralPushMovesALoneCubeByLengthMinusContactOffset) {
  ReferenceWorld world(MakeScenario({{ShapeClass::kCube, 0.5, 0.0, 0.0}, {ShapeClass::kCube, 0.35, 0.15, 0.3}}));
  const ObjectPose cube0 = world.Pose(0), far0 = world.Pose(1);
  const double start_x = 0.42, length = 0.1;
  const ActionReport r = world.Push({{start_x, cube0.p_W.y()}, 0.0, length, 0.01});
  ASSERT_EQ(r.status, ActionStatus::kDone);
  // The pusher's front face (6.35 mm ahead of its centre) meets the cube's back face.
  const double contact_offset = (cube0.p_W.x() - 0.0225) - (start_x + 0.00635);
  const ObjectPose cube1 = world.Pose(0);
  EXPECT_NEAR(cube1.p_W.x() - cube0.p_W.x(), length - contact_offset, 0.003);
  EXPECT_NEAR(cube1.p_W.y(), cube0.p_W.y(), 0.002);
  EXPECT_LT(cube0.q_WB.angularDistance(cube1.q_WB), 2.0 * models::kPi / 180.0);
  EXPECT_LT((world.Pose(1).p_W - far0.p_W).norm(), 1e-4);
  EXPECT_EQ(r.moved, std::vector<int>{0});
}

TEST(ReferenceWorld, PushOntoAnObjectIsBlockedOnDescent) {
  ReferenceWorld world(MakeScenario({{ShapeClass::kCube, 0.5, 0.0, 0.0}}));
  const ActionReport r = world.Push({{0.505, 0.0}, 0.0, 0.05, 0.01});
  EXPECT_EQ(r.status, ActionStatus::kBlockedOnDescent);
  EXPECT_EQ(r.blocking, std::vector<int>{0});
  EXPECT_EQ(r.message, "push: the closed gripper would land on object(s) 0");
  EXPECT_EQ(world.Pose(0).p_W, r.final_poses[0].p_W);
}

TEST(ReferenceWorld, InvalidPushIsRefused) {
  ReferenceWorld world(MakeScenario({{ShapeClass::kCube, 0.5, 0.0, 0.0}}));
  const ActionReport r = world.Push({{0.4, 0.0}, 0.0, 0.3, 0.01});
  EXPECT_EQ(r.status, ActionStatus::kInvalid);
  EXPECT_EQ(r.message,
            "push: length must be in (0, 0.15] m and height in [0, 0.1] m, all finite (got length 0.3, height 0.01)");
}

TEST(ReferenceWorld, GraspLiftsAnIsolatedCube) {
  ReferenceWorld world(MakeScenario({{ShapeClass::kCube, 0.5, 0.0, 0.3}, {ShapeClass::kRect, 0.4, 0.15, 0.0}}));
  const ObjectPose cube = world.Pose(0);
  const GraspReport r = world.Grasp({cube.p_W.head<2>(), cube.yaw_rad});
  EXPECT_EQ(r.status, ActionStatus::kDone);
  EXPECT_TRUE(r.success);
  EXPECT_TRUE(r.target_lifted);
  EXPECT_NEAR(r.opening_m, 0.045, 0.002);
  EXPECT_TRUE(world.removed(0));
  EXPECT_FALSE(world.removed(1));
}

TEST(ReferenceWorld, GraspFailsWhenBoxedInOnBothFingerSides) {
  // Neighbours 2 mm away on both sides of the closing axis: the open fingers land on them.
  ReferenceWorld world(MakeScenario({{ShapeClass::kCube, 0.5, 0.0, 0.0},
                                     {ShapeClass::kCube, 0.5, 0.047, 0.0},
                                     {ShapeClass::kCube, 0.5, -0.047, 0.0}}));
  const GraspReport r = world.Grasp({world.Pose(0).p_W.head<2>(), models::kPi / 2});
  EXPECT_FALSE(r.success);
  EXPECT_EQ(r.status, ActionStatus::kBlockedOnDescent);
  EXPECT_FALSE(world.removed(0));
}

TEST(ReferenceWorld, PreShapedFingersPassBetweenCloseNeighbours) {
  // Neighbours 20 mm from the cube along the closing axis: fully open pads land on them, pads
  // opened to 65 mm pass between and hold the cube.
  const Scenario scenario = MakeScenario(
      {{ShapeClass::kCube, 0.5, 0.0, 0.0}, {ShapeClass::kCube, 0.565, 0.0, 0.0}, {ShapeClass::kCube, 0.435, 0.0, 0.0}});
  ReferenceWorld open_world(scenario);
  EXPECT_EQ(open_world.Grasp({open_world.Pose(0).p_W.head<2>(), 0.0}).status, ActionStatus::kBlockedOnDescent);
  ReferenceWorld world(scenario);
  const GraspReport r = world.Grasp({world.Pose(0).p_W.head<2>(), 0.0, 0.065});
  EXPECT_EQ(r.status, ActionStatus::kDone);
  EXPECT_TRUE(r.success);
  EXPECT_NEAR(r.opening_m, 0.045, 0.002);
}

TEST(ReferenceWorld, GraspOpeningBeyondTheStrokeIsRefused) {
  ReferenceWorld world(MakeScenario({{ShapeClass::kCube, 0.5, 0.0, 0.0}}));
  for (double opening : {0.0, 0.09, std::nan("")}) {
    const GraspReport r = world.Grasp({world.Pose(0).p_W.head<2>(), 0.0, opening});
    EXPECT_EQ(r.status, ActionStatus::kInvalid) << opening;
    EXPECT_FALSE(r.message.empty());
  }
  EXPECT_EQ(world.Grasp({world.Pose(0).p_W.head<2>(), 0.0, 0.09}).message,
            "grasp: opening must be in (0, 0.085] m and centre and yaw finite (got opening 0.09)");
}

TEST(ReferenceWorld, GraspHoldingNeighboursButNotTheTargetFails) {
  // Three half-cubes side by side fit within the stroke: the pads squeeze the outer two.
  ReferenceWorld world(MakeScenario({{ShapeClass::kHalfCube, 0.5, 0.0, models::kPi / 2},
                                     {ShapeClass::kHalfCube, 0.5, 0.0235, models::kPi / 2},
                                     {ShapeClass::kHalfCube, 0.5, -0.0235, models::kPi / 2}}));
  const GraspReport r = world.Grasp({world.Pose(0).p_W.head<2>(), models::kPi / 2});
  EXPECT_EQ(r.status, ActionStatus::kDone);
  EXPECT_FALSE(r.success);
  EXPECT_FALSE(r.contact_left && r.contact_right);
  EXPECT_FALSE(world.removed(0));
}

// For every object of a suite settled at `margin_m`: the gap to its nearest neighbour in the
// world's collision geometry (the footprints ObservePlanar reports), sorted.
std::vector<double> NearestNeighbourGaps(const char* suite, double margin_m) {
  std::vector<double> gaps;
  WorldConfig config;
  config.collision_margin_m = margin_m;
  for (const auto& file : SuiteFiles(suite)) {
    const ReferenceWorld world(LoadScenario(file), config);
    const models::PlanarWorld w = ObservePlanar(world);
    for (int i = 0; i < w.state.num_objects; ++i) {
      double depth = -1.0;
      for (int j = 0; j < w.state.num_objects; ++j) {
        if (j != i)
          depth = std::max(depth, models::FootprintOverlapDepth(models::WorldFootprint(w.scene, w.state, i),
                                                                models::WorldFootprint(w.scene, w.state, j)));
      }
      gaps.push_back(-depth);
    }
  }
  std::sort(gaps.begin(), gaps.end());
  return gaps;
}

TEST(ReferenceWorld, PublishedNeighboursTouchAtTheOneMillimetreMarginOnly) {
  // The hard scenes were settled in PyBullet with its 1 mm hull margin: with the same margin most
  // blocks rest against a neighbour; at true dimensions they sit about 2 mm apart.
  const std::vector<double> at_1mm = NearestNeighbourGaps("vft-hard", 0.001);
  const std::vector<double> at_0mm = NearestNeighbourGaps("vft-hard", 0.0);
  auto share_within = [](const std::vector<double>& gaps, double d) {
    return static_cast<double>(std::count_if(gaps.begin(), gaps.end(), [d](double g) { return g < d; })) /
           static_cast<double>(gaps.size());
  };
  EXPECT_LT(at_1mm[at_1mm.size() / 2], 0.0002);
  EXPECT_GT(share_within(at_1mm, 0.0002), 0.7);
  EXPECT_GT(at_0mm[at_0mm.size() / 2], 0.0015);
  EXPECT_LT(share_within(at_0mm, 0.0002), 0.05);
}

TEST(ReferenceWorld, CollisionMarginGrowsEveryBodyAndIsChecked) {
  // A cube rests 1 mm higher and a grasp across it closes 2 mm wider.
  WorldConfig config;
  config.collision_margin_m = 0.001;
  ReferenceWorld world(MakeScenario({{ShapeClass::kCube, 0.5, 0.0, 0.0}}), config);
  EXPECT_NEAR(world.Pose(0).p_W.z(), 0.0235, 2e-4);
  const GraspReport r = world.Grasp({world.Pose(0).p_W.head<2>(), 0.0});
  EXPECT_TRUE(r.success);
  EXPECT_NEAR(r.opening_m, 0.047, 0.002);
  config.collision_margin_m = 0.006;
  try {
    ReferenceWorld bad(MakeScenario({{ShapeClass::kCube, 0.5, 0.0, 0.0}}), config);
    FAIL() << "a 6 mm margin was accepted";
  } catch (const std::invalid_argument& e) {
    EXPECT_STREQ(e.what(), "reference world: collision margin must be in [0, 5] mm (got 6 mm)");
  }
}

// The controller's tool pose: top-down, closing axis at `yaw` (drivers::Ur5eKinematics::TopDownPose).
Eigen::Isometry3d ToolPose(double x, double y, double z, double yaw) {
  Eigen::Isometry3d X = Eigen::Isometry3d::Identity();
  X.translate(Eigen::Vector3d(x, y, z));
  X.rotate(Eigen::AngleAxisd(yaw, Eigen::Vector3d::UnitZ()) * Eigen::AngleAxisd(models::kPi, Eigen::Vector3d::UnitX()));
  return X;
}

// Moves the arm gripper in a straight line at `speed` (one pose per world step), holding the opening.
ArmGripperState MoveArm(ReferenceWorld& world, const Eigen::Vector3d& from, const Eigen::Vector3d& to, double yaw,
                        double speed_mps, double opening_m) {
  const int steps =
      std::max(1, static_cast<int>(std::ceil((to - from).norm() / (speed_mps * world.config().time_step_s))));
  ArmGripperState s;
  for (int k = 1; k <= steps; ++k) {
    const Eigen::Vector3d p = from + (to - from) * (static_cast<double>(k) / steps);
    s = world.StepArm({ToolPose(p.x(), p.y(), p.z(), yaw), opening_m, 40.0});
  }
  return s;
}

TEST(ReferenceWorld, ArmGripperPushesWhereTheControllerMovesIt) {
  ReferenceWorld world(MakeScenario({{ShapeClass::kCube, 0.5, 0.0, 0.0}, {ShapeClass::kCube, 0.35, 0.15, 0.3}}));
  const ObjectPose cube0 = world.Pose(0), far0 = world.Pose(1);
  world.AttachArmGripper({ToolPose(0.42, 0.0, 0.10, 0.0), 0.0, 40.0});
  ASSERT_TRUE(world.arm_attached());
  // Close, descend behind the cube, push 10 cm along +x at the push speed, lift.
  for (int k = 0; k < 240; ++k) world.StepArm({ToolPose(0.42, 0.0, 0.10, 0.0), 0.0, 40.0});
  MoveArm(world, {0.42, 0.0, 0.10}, {0.42, 0.0, 0.01}, 0.0, 0.1, 0.0);
  const ArmGripperState closed = MoveArm(world, {0.42, 0.0, 0.01}, {0.52, 0.0, 0.01}, 0.0, 0.05, 0.0);
  MoveArm(world, {0.52, 0.0, 0.01}, {0.52, 0.0, 0.10}, 0.0, 0.1, 0.0);
  EXPECT_NEAR(closed.opening_m, 0.0, 1e-3);
  for (int k = 0; k < 480; ++k) world.StepArm({ToolPose(0.52, 0.0, 0.10, 0.0), 0.0, 40.0});
  // As world.Push: the pads' front face (6.35 mm ahead of the tool point) meets the cube's back face.
  const double contact_offset = (cube0.p_W.x() - 0.0225) - (0.42 + 0.00635);
  EXPECT_NEAR(world.Pose(0).p_W.x() - cube0.p_W.x(), 0.1 - contact_offset, 0.004);
  EXPECT_NEAR(world.Pose(0).p_W.y(), cube0.p_W.y(), 0.003);
  EXPECT_LT((world.Pose(1).p_W - far0.p_W).norm(), 1e-4);
  world.DetachArmGripper();
  EXPECT_FALSE(world.arm_attached());
}

TEST(ReferenceWorld, ArmGripperGraspsAndLiftsWithTheCommandedOpening) {
  ReferenceWorld world(MakeScenario({{ShapeClass::kCube, 0.5, 0.0, 0.3}, {ShapeClass::kRect, 0.4, 0.15, 0.0}}));
  const ObjectPose cube = world.Pose(0);
  const double x = cube.p_W.x(), y = cube.p_W.y(), yaw = cube.yaw_rad;
  world.AttachArmGripper({ToolPose(x, y, 0.12, yaw), kGripperMaxOpening_m, 40.0});
  ArmGripperState s = MoveArm(world, {x, y, 0.12}, {x, y, 0.12}, yaw, 0.1, 0.065);  // pre-shape
  for (int k = 0; k < 120; ++k) s = world.StepArm({ToolPose(x, y, 0.12, yaw), 0.065, 40.0});
  EXPECT_NEAR(s.opening_m, 0.065, 1e-3);
  MoveArm(world, {x, y, 0.12}, {x, y, 0.005}, yaw, 0.1, 0.065);
  for (int k = 0; k < 240; ++k) s = world.StepArm({ToolPose(x, y, 0.005, yaw), 0.0, 40.0});
  EXPECT_NEAR(s.opening_m, 0.045, 0.002);  // stopped on the 45 mm cube
  EXPECT_TRUE(s.target_left && s.target_right);
  s = MoveArm(world, {x, y, 0.005}, {x, y, 0.205}, yaw, 0.2, 0.0);
  EXPECT_GT(world.Pose(0).p_W.z() - cube.p_W.z(), 0.15);
  EXPECT_TRUE(s.target_left && s.target_right);
  // Opening lets go: the cube falls back to the table.
  for (int k = 0; k < 480; ++k) s = world.StepArm({ToolPose(x, y, 0.205, yaw), kGripperMaxOpening_m, 40.0});
  EXPECT_NEAR(world.Pose(0).p_W.z(), cube.p_W.z(), 0.005);
  EXPECT_FALSE(s.target_left || s.target_right);
}

}  // namespace
}  // namespace foresight::sim_hil
