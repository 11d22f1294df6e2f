#include "foresight/rt/safety.hpp"

#include "foresight/drivers/motion.hpp"

#include <gtest/gtest.h>

namespace foresight::rt {
namespace {

// Square blocks (side `size_m`, height `height_m`) at the given centres; the first is the target.
struct Block {
  double x, y, size_m, height_m;
};

models::PlanarWorld World(std::initializer_list<Block> blocks) {
  models::PlanarWorld w;
  for (const Block& b : blocks) {
    w.scene.objects.push_back(models::MakeUnknownObjectModel(
        models::Footprint(models::ConvexPolygon::Box({0, 0}, 0.5 * b.size_m, 0.5 * b.size_m)), b.height_m));
    w.state.pose(w.state.num_objects++) = {b.x, b.y, 0.0};
  }
  return w;
}

models::Push Push(double x, double y, double direction_rad, double length_m) {
  models::Push p;
  p.start_W = {x, y};
  p.direction_rad = direction_rad;
  p.length_m = length_m;
  p.height_m = 0.01;
  return p;
}

TEST(SafetyChecker, APushIntoBlocksOfTheUsualHeightIsSafe) {
  // The pads push the 45 mm blocks; the fingers pass above them.
  const models::PlanarWorld w = World({{0.50, 0.0, 0.045, 0.046}, {0.55, 0.0, 0.045, 0.046}});
  EXPECT_TRUE(SafetyChecker().CheckPush(w, Push(0.44, 0.0, 0.0, 0.10), 0.15).safe);
}

TEST(SafetyChecker, APushWhoseSweepWouldHitATallObjectIsRefusedNamingIt) {
  const models::PlanarWorld w = World({{0.40, 0.20, 0.045, 0.046}, {0.50, 0.0, 0.045, 0.046}, {0.56, 0.0, 0.05, 0.20}});
  const SafetyVerdict v = SafetyChecker().CheckPush(w, Push(0.44, 0.0, 0.0, 0.10), 0.15);
  ASSERT_FALSE(v.safe);
  EXPECT_EQ(v.object, 2);
  EXPECT_EQ(v.segment, "push line");
  EXPECT_EQ(v.part, "body");  // 90 mm along the push, it reaches the tall object first
  EXPECT_EQ(v.Describe(), "push line: the body would hit object 2 (0.200 m tall)");
  // The same push stopping short of it is safe.
  EXPECT_TRUE(SafetyChecker().CheckPush(w, Push(0.44, 0.0, 0.0, 0.04), 0.15).safe);
}

TEST(SafetyChecker, ThePadsMayTouchOnlyWhatThePushModelMoves) {
  // The push meets block 0 and pushes it into block 1.
  const models::PlanarWorld w = World({{0.50, 0.0, 0.045, 0.046}, {0.56, 0.0, 0.045, 0.046}});
  const models::Push push = Push(0.44, 0.0, 0.0, 0.10);
  // A model that moves both: safe. One that moves block 0 only: the pads would reach block 1
  // where the model leaves it, so the push is refused naming it.
  models::PlanarState both = w.state, first_only = w.state;
  both.pose(0).x_m += 0.05, both.pose(1).x_m += 0.05;
  first_only.pose(0).x_m += 0.05;
  EXPECT_TRUE(SafetyChecker().CheckPush(w, push, 0.15, &both).safe);
  const SafetyVerdict v = SafetyChecker().CheckPush(w, push, 0.15, &first_only);
  ASSERT_FALSE(v.safe);
  EXPECT_EQ(v.segment, "push line");
  EXPECT_EQ(v.part, "pads");
  EXPECT_EQ(v.object, 1);
  // A model that moves nothing: the first block the pads meet is refused.
  EXPECT_EQ(SafetyChecker().CheckPush(w, push, 0.15, &w.state).object, 0);
}

TEST(SafetyChecker, TheLiftIsJudgedWhereThePushLeavesTheObjects) {
  // A tall object the push line stops short of: the lift is safe where it stands, but refused
  // when the model puts it under the lifting gripper.
  const models::PlanarWorld w = World({{0.64, 0.0, 0.045, 0.20}});
  const models::Push push = Push(0.44, 0.0, 0.0, 0.10);
  EXPECT_TRUE(SafetyChecker().CheckPush(w, push, 0.15, &w.state).safe);
  models::PlanarState under = w.state;
  under.pose(0).x_m = 0.54;
  const SafetyVerdict v = SafetyChecker().CheckPush(w, push, 0.15, &under);
  ASSERT_FALSE(v.safe);
  EXPECT_EQ(v.segment, "push lift");
  EXPECT_EQ(v.object, 0);
}

TEST(SafetyChecker, DescentsLandOnNothing) {
  const models::PlanarWorld w = World({{0.50, 0.0, 0.045, 0.046}, {0.60, 0.0, 0.045, 0.046}});
  // Closed pads coming down onto a block.
  const SafetyVerdict push = SafetyChecker().CheckPush(w, Push(0.51, 0.0, 0.0, 0.05), 0.15);
  ASSERT_FALSE(push.safe);
  EXPECT_EQ(push.segment, "push descent");
  EXPECT_EQ(push.object, 0);
  // A grasp of the target opened to 65 mm clears it; opened to 40 mm its pads would land on it;
  // across the pair the open pads would land on the neighbour.
  models::Grasp g;
  g.pose_W = {0.50, 0.0, 0.0};
  g.opening_m = 0.065;
  EXPECT_TRUE(SafetyChecker().CheckGrasp(w, g, 0.15, 0.005).safe);
  g.opening_m = 0.030;
  EXPECT_EQ(SafetyChecker().CheckGrasp(w, g, 0.15, 0.005).object, 0);
  g.opening_m = 0.085;
  g.pose_W = {0.55, 0.0, 0.0};  // between the two: each pad over one block
  const SafetyVerdict grasp = SafetyChecker().CheckGrasp(w, g, 0.15, 0.005);
  ASSERT_FALSE(grasp.safe);
  EXPECT_EQ(grasp.segment, "grasp descent");
  EXPECT_EQ(grasp.part, "pads");
}

// The arm's set points as the motion generator makes them for a straight travel of the tool
// (pointing down, closing axis along x) from `a` to `b`, elbow up; the base at the world origin.
ArmPath Travel(const drivers::Ur5eKinematics& k, const Eigen::Vector3d& a, const Eigen::Vector3d& b) {
  drivers::JointVector q_ref, q;
  q_ref << 3.14159, -1.6, 1.6, -1.57, -1.57, 0.0;
  EXPECT_TRUE(k.Inverse(drivers::Ur5eKinematics::TopDownPose(a, 0.0), q_ref, q));
  drivers::MotionGenerator g(k, drivers::MotionLimits{}, 0.004);
  g.Reset(q);
  g.Enqueue(drivers::Primitive::PushLine(b.x(), b.y(), 0.25));
  ArmPath path;
  path.segments.push_back({"travel", true});
  path.samples.push_back({q, 0, 0.0});
  do path.samples.push_back({g.Step(false).q_rad, 0, 0.0});
  while (!g.idle());
  EXPECT_EQ(g.error(), drivers::MotionError::kNone);
  return path;
}

SafetyVerdict CheckTravel(const models::PlanarWorld& w, const Eigen::Vector3d& a, const Eigen::Vector3d& b) {
  const drivers::Ur5eKinematics k(0.174);
  return SafetyChecker().CheckArm(w, k, Eigen::Isometry3d::Identity(), Travel(k, a, b));
}

TEST(SafetyChecker, TheArmTravellingAboveBlocksOfTheUsualHeightIsSafe) {
  const models::PlanarWorld w =
      World({{0.40, 0.0, 0.045, 0.046}, {0.35, 0.05, 0.045, 0.094}, {0.30, -0.08, 0.045, 0.046}});
  EXPECT_TRUE(CheckTravel(w, {0.45, 0.0, 0.10}, {0.28, 0.0, 0.10}).safe);
}

TEST(SafetyChecker, AnObjectBesideTheTravelLineThatTheGripperClearsIsRefusedNamingTheWrist) {
  // 38 mm beside the line: clear of the body (32.5 mm) but not of the last wrist above it (45 mm).
  const models::PlanarWorld w = World({{0.38, 0.058, 0.04, 0.30}});
  const SafetyVerdict v = CheckTravel(w, {0.45, 0.0, 0.10}, {0.30, 0.0, 0.10});
  ASSERT_FALSE(v.safe);
  EXPECT_EQ(v.Describe(), "travel: the wrist 3 would hit object 0 (0.300 m tall)");
  // 10 mm farther out it clears the wrist too.
  EXPECT_TRUE(CheckTravel(World({{0.38, 0.068, 0.04, 0.30}}), {0.45, 0.0, 0.10}, {0.30, 0.0, 0.10}).safe);
}

TEST(SafetyChecker, AnObjectUnderTheForearmsPathIsRefusedNamingTheForearm) {
  // Travelling at the safe height the forearm's wrist end passes 0.37 m up, 0.14 m behind and
  // 0.08 m beside the tool: an object reaching into it is hit, one just below it is not.
  const SafetyVerdict v = CheckTravel(World({{0.22, -0.08, 0.04, 0.33}}), {0.45, 0.0, 0.10}, {0.28, 0.0, 0.10});
  ASSERT_FALSE(v.safe);
  EXPECT_EQ(v.Describe(), "travel: the forearm would hit object 0 (0.330 m tall)");
  EXPECT_TRUE(CheckTravel(World({{0.22, -0.08, 0.04, 0.30}}), {0.45, 0.0, 0.10}, {0.28, 0.0, 0.10}).safe);
}

TEST(SafetyChecker, ALinkBelowTheTableIsRefusedNamingTheTable) {
  const drivers::Ur5eKinematics k(0.174);
  // The upper arm turned 0.6 rad below the horizontal (the elbow 8 cm under the table top).
  drivers::JointVector q_low;
  q_low << 0.0, 0.6, -1.2, -1.57, -1.57, 0.0;
  ArmPath path;
  path.segments.push_back({"reach", false});
  path.samples = {{q_low, 0, 0.0}, {q_low, 0, 0.0}};
  const SafetyVerdict v = SafetyChecker().CheckArm(World({}), k, Eigen::Isometry3d::Identity(), path);
  ASSERT_FALSE(v.safe);
  EXPECT_EQ(v.Describe(), "reach: the upper arm would hit the table");
  // The same arm standing on a plinth 0.2 m high clears it.
  Eigen::Isometry3d X_WB = Eigen::Isometry3d::Identity();
  X_WB.translation().z() = 0.20;
  EXPECT_TRUE(SafetyChecker().CheckArm(World({}), k, X_WB, path).safe);
}

}  // namespace
}  // namespace foresight::rt
