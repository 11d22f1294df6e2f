#include "foresight/drivers/motion.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <vector>

namespace foresight::drivers {
namespace {

constexpr double kDt = 0.004;

JointVector Home() {
  JointVector q;
  q << 0.0, -1.9, 1.9, -1.57, -1.57, 0.0;
  return q;
}

// Runs the generator to idle (or failure); returns every set point.
std::vector<JointVector> RunToEnd(MotionGenerator& g, int max_cycles = 20000) {
  std::vector<JointVector> q;
  for (int i = 0; i < max_cycles; ++i) {
    const MotionOutput out = g.Step(false);
    q.push_back(out.q_rad);
    if (out.status == MotionStatus::kIdle || out.status == MotionStatus::kFailed) break;
  }
  return q;
}

void ExpectWithinLimits(const std::vector<JointVector>& q, const JointVector& q0, const MotionLimits& limits) {
  JointVector prev = q0;
  JointVector prev_v = JointVector::Zero();
  for (std::size_t i = 0; i < q.size(); ++i) {
    const JointVector v = (q[i] - prev) / kDt;
    const JointVector a = (v - prev_v) / kDt;
    for (int j = 0; j < 6; ++j) {
      ASSERT_LE(std::abs(v[j]), limits.max_velocity_rad_s[j] * (1 + 1e-9)) << "cycle " << i << " joint " << j;
      ASSERT_LE(std::abs(a[j]), limits.max_acceleration_rad_s2[j] * 1.05 + 1e-6) << "cycle " << i << " joint " << j;
    }
    prev = q[i];
    prev_v = v;
  }
}

TEST(MotionGenerator, JointMoveArrivesExactlyWithinLimits) {
  const Ur5eKinematics k(0.174);
  MotionLimits limits;
  MotionGenerator g(k, limits, kDt);
  g.Reset(Home());
  JointVector goal = Home();
  goal[0] += 1.0;
  goal[3] -= 0.5;
  ASSERT_TRUE(g.Enqueue(Primitive::MoveJoints(goal)));
  const auto q = RunToEnd(g);
  EXPECT_LT((q.back() - goal).norm(), 1e-12);
  ExpectWithinLimits(q, Home(), limits);
  EXPECT_TRUE(g.idle());
}

TEST(MotionGenerator, PlannerActionSequenceStaysOnStraightLines) {
  const Ur5eKinematics k(0.174);
  MotionLimits limits;
  MotionGenerator g(k, limits, kDt);
  g.Reset(Home());
  ASSERT_TRUE(g.Enqueue(Primitive::MoveAbove(0.45, -0.05, 0.15, 0.3)));
  auto q = RunToEnd(g);
  const Eigen::Isometry3d above = k.Forward(q.back());
  EXPECT_LT((above.translation() - Eigen::Vector3d(0.45, -0.05, 0.15)).norm(), 1e-9);
  EXPECT_LT((above.linear() - Ur5eKinematics::TopDownPose({0, 0, 0}, 0.3).linear()).norm(), 1e-9);
  ExpectWithinLimits(q, Home(), limits);

  // Descend, push 0.1 m along +y, lift: each a straight line with the orientation held.
  struct Leg {
    Primitive primitive;
    Eigen::Vector3d end;
  };
  const Leg legs[] = {{Primitive::Descend(0.01), {0.45, -0.05, 0.01}},
                      {Primitive::PushLine(0.45, 0.05), {0.45, 0.05, 0.01}},
                      {Primitive::Lift(0.2), {0.45, 0.05, 0.2}}};
  for (const Leg& leg : legs) {
    const JointVector q0 = g.setpoint_rad();
    const Eigen::Vector3d start = k.Forward(q0).translation();
    ASSERT_TRUE(g.Enqueue(leg.primitive));
    q = RunToEnd(g);
    ASSERT_EQ(g.error(), MotionError::kNone);
    const Eigen::Vector3d dir = (leg.end - start).normalized();
    for (const JointVector& qi : q) {
      const Eigen::Isometry3d X = k.Forward(qi);
      const Eigen::Vector3d off = X.translation() - start;
      EXPECT_LT((off - off.dot(dir) * dir).norm(), 1e-9);
      EXPECT_LT((X.linear() - above.linear()).norm(), 1e-9);
    }
    EXPECT_LT((k.Forward(q.back()).translation() - leg.end).norm(), 1e-9);
    ExpectWithinLimits(q, q0, limits);
  }
}

TEST(MotionGenerator, PushUsesThePushSpeed) {
  const Ur5eKinematics k(0.174);
  MotionLimits limits;
  MotionGenerator g(k, limits, kDt);
  JointVector q0;
  ASSERT_TRUE(k.Inverse(Ur5eKinematics::TopDownPose({0.4, 0.0, 0.01}, 0.0), Home(), q0));
  g.Reset(q0);
  ASSERT_TRUE(g.Enqueue(Primitive::PushLine(0.5, 0.0)));
  const auto q = RunToEnd(g);
  double max_speed = 0.0;
  for (std::size_t i = 1; i < q.size(); ++i) {
    max_speed = std::max(max_speed, (k.Forward(q[i]).translation() - k.Forward(q[i - 1]).translation()).norm() / kDt);
  }
  EXPECT_NEAR(max_speed, limits.push_speed_m_s, 1e-6);
}

TEST(MotionGenerator, ALineThroughTheElbowSingularityIsRefusedBeforeItMoves) {
  // A push, home, then a grasp at the workspace's far edge and a lift straight up (a controller
  // episode on a published scene): the lift stretches the arm until the elbow is straight, where
  // the nearest inverse-kinematics solution switches branch and the joints would jump.
  const Ur5eKinematics k(0.174);
  MotionGenerator g(k, MotionLimits{}, kDt);
  JointVector q_ref, q0;
  q_ref << 0.0, -1.6, 1.6, -1.57, -1.57, 0.0;
  ASSERT_TRUE(k.Inverse(Ur5eKinematics::TopDownPose({0.45, 0.0, 0.3}, 0.0), q_ref, q0));
  g.Reset(q0);
  const double yaw = -0.230, x = 0.468 + 0.15 * std::cos(yaw), y = 0.0322 + 0.15 * std::sin(yaw);
  for (const Primitive& p :
       {Primitive::MoveAbove(0.468, 0.0322, 0.15, yaw), Primitive::Descend(0.01), Primitive::PushLine(x, y),
        Primitive::Lift(0.15), Primitive::MoveAbove(0.45, 0.0, 0.3, 0.0),
        Primitive::MoveAbove(0.6688, 0.0072, 0.15, 1.524), Primitive::Descend(0.005)}) {
    ASSERT_TRUE(g.Enqueue(p));
  }
  const std::vector<JointVector> before = RunToEnd(g);
  ASSERT_EQ(g.error(), MotionError::kNone);
  ASSERT_TRUE(g.Enqueue(Primitive::Lift(0.205)));
  const MotionOutput out = g.Step(false);
  EXPECT_EQ(out.status, MotionStatus::kFailed);
  EXPECT_EQ(g.error(), MotionError::kSingular);
  EXPECT_EQ(out.q_rad, before.back());
}

TEST(MotionGenerator, UnreachableTargetFailsAndHolds) {
  const Ur5eKinematics k(0.174);
  MotionGenerator g(k, MotionLimits{}, kDt);
  g.Reset(Home());
  ASSERT_TRUE(g.Enqueue(Primitive::MoveAbove(1.5, 0.0, 0.1, 0.0)));
  ASSERT_TRUE(g.Enqueue(Primitive::MoveJoints(JointVector::Zero())));
  const MotionOutput out = g.Step(false);
  EXPECT_EQ(out.status, MotionStatus::kFailed);
  EXPECT_EQ(g.error(), MotionError::kUnreachable);
  EXPECT_EQ(out.q_rad, Home());
  EXPECT_EQ(g.Step(false).status, MotionStatus::kFailed);  // queue was cleared; holds
}

TEST(MotionGenerator, JointTargetOutsideLimitsFails) {
  const Ur5eKinematics k;
  MotionLimits limits;
  limits.max_position_rad[2] = 2.0;
  MotionGenerator g(k, limits, kDt);
  g.Reset(Home());
  JointVector goal = Home();
  goal[2] = 2.5;
  g.Enqueue(Primitive::MoveJoints(goal));
  EXPECT_EQ(g.Step(false).status, MotionStatus::kFailed);
  EXPECT_EQ(g.error(), MotionError::kJointLimit);
}

TEST(MotionGenerator, JointLimitsChooseTheIkBranch) {
  const Ur5eKinematics k(0.174);
  MotionLimits limits;
  limits.min_position_rad[2] = -3.0;
  limits.max_position_rad[2] = -0.1;  // elbow bent the other way from Home()
  MotionGenerator g(k, limits, kDt);
  g.Reset(Home());
  ASSERT_TRUE(g.Enqueue(Primitive::MoveAbove(0.45, 0.0, 0.15, 0.0)));
  ASSERT_TRUE(g.Enqueue(Primitive::Descend(0.02)));
  const auto q = RunToEnd(g);
  ASSERT_EQ(g.error(), MotionError::kNone);
  EXPECT_LT(q.back()[2], -0.1);
  EXPECT_LT((k.Forward(q.back()).translation() - Eigen::Vector3d(0.45, 0.0, 0.02)).norm(), 1e-9);
}

TEST(MotionGenerator, GripperPrimitiveWaitsForTheGripper) {
  const Ur5eKinematics k;
  MotionGenerator g(k, MotionLimits{}, kDt);
  g.Reset(Home());
  g.Enqueue(Primitive::CloseGripper(80.0));
  const MotionOutput first = g.Step(true);
  EXPECT_TRUE(first.gripper_command);
  EXPECT_TRUE(first.closing);
  EXPECT_EQ(first.force_n, 80.0);
  EXPECT_EQ(first.status, MotionStatus::kWaitGripper);
  for (int i = 0; i < 10; ++i) EXPECT_EQ(g.Step(true).status, MotionStatus::kWaitGripper);
  EXPECT_EQ(g.Step(false).status, MotionStatus::kIdle);
}

TEST(MotionGenerator, QueueHasFixedCapacity) {
  const Ur5eKinematics k;
  MotionGenerator g(k, MotionLimits{}, kDt);
  for (int i = 0; i < MotionGenerator::kQueueCapacity; ++i) EXPECT_TRUE(g.Enqueue(Primitive::OpenGripper(85.0)));
  EXPECT_FALSE(g.Enqueue(Primitive::OpenGripper(85.0)));
}

}  // namespace
}  // namespace foresight::drivers
