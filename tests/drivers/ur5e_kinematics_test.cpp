#include "foresight/drivers/ur5e_kinematics.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <numbers>

namespace foresight::drivers {
namespace {

constexpr double kPi = std::numbers::pi;

double PoseError(const Eigen::Isometry3d& a, const Eigen::Isometry3d& b) {
  return (a.translation() - b.translation()).norm() + (a.linear() - b.linear()).norm();
}

TEST(Ur5eKinematics, ZeroConfigurationMatchesThePublishedGeometry) {
  const Ur5eKinematics k;
  const Eigen::Vector3d p = k.ForwardFlange(JointVector::Zero()).translation();
  // Arm stretched along -x: x = a2 + a3, y = -(d4 + d6), z = d1 - d5.
  EXPECT_NEAR(p.x(), -0.8172, 1e-12);
  EXPECT_NEAR(p.y(), -0.2329, 1e-12);
  EXPECT_NEAR(p.z(), 0.0628, 1e-12);
}

TEST(Ur5eKinematics, JointFramesLieThePublishedLengthsApart) {
  const Ur5eKinematics k;
  const std::array<Eigen::Isometry3d, 6> X = k.Frames(JointVector::Zero());
  // Stretched along -x: shoulder d1 up, elbow a2 and wrist 1 a3 out, then d4 along -y, d5 down,
  // d6 along -y to the flange.
  const Eigen::Vector3d expected[6] = {{0, 0, 0.1625},
                                       {-0.425, 0, 0.1625},
                                       {-0.8172, 0, 0.1625},
                                       {-0.8172, -0.1333, 0.1625},
                                       {-0.8172, -0.1333, 0.0628},
                                       {-0.8172, -0.2329, 0.0628}};
  for (std::size_t i = 0; i < X.size(); ++i)
    EXPECT_LT((X[i].translation() - expected[i]).norm(), 1e-12) << "frame " << i + 1;
  EXPECT_LT(PoseError(X[5], k.ForwardFlange(JointVector::Zero())), 1e-12);
}

TEST(Ur5eKinematics, ToolOffsetIsAlongTheFlangeZ) {
  const Ur5eKinematics k(0.174);
  JointVector q;
  q << 0.3, -1.2, 1.5, -1.9, -1.57, 0.4;
  const Eigen::Isometry3d X_BF = k.ForwardFlange(q);
  EXPECT_LT((k.Forward(q).translation() - (X_BF.translation() + 0.174 * X_BF.linear().col(2))).norm(), 1e-12);
}

TEST(Ur5eKinematics, EverySolutionReproducesThePoseOnAWorkspaceGrid) {
  const Ur5eKinematics k(0.174);
  int poses = 0;
  for (double x = 0.276; x <= 0.7241; x += 0.112) {
    for (double y = -0.224; y <= 0.2241; y += 0.112) {
      for (double z : {0.01, 0.1, 0.3}) {
        for (double yaw : {-kPi / 2, -0.3, 0.0, kPi / 4, kPi}) {
          const Eigen::Isometry3d X = Ur5eKinematics::TopDownPose({x, y, z}, yaw);
          std::array<JointVector, 8> solutions;
          const int n = k.InverseAll(X, solutions);
          ASSERT_GE(n, 2) << x << " " << y << " " << z;  // top-down poses lose the far-side branches
          for (int i = 0; i < n; ++i) {
            EXPECT_LT(PoseError(k.Forward(solutions[static_cast<std::size_t>(i)]), X), 1e-9) << i;
          }
          ++poses;
        }
      }
    }
  }
  EXPECT_EQ(poses, 5 * 5 * 3 * 5);
}

TEST(Ur5eKinematics, RandomConfigurationsRoundTrip) {
  const Ur5eKinematics k(0.1);
  std::uint64_t s = 12345;
  auto next = [&] {
    s = s * 6364136223846793005ULL + 1442695040888963407ULL;
    return static_cast<double>(s >> 11) * 0x1.0p-53 * 2.0 * kPi - kPi;
  };
  for (int trial = 0; trial < 200; ++trial) {
    JointVector q;
    for (int j = 0; j < 6; ++j) q[j] = next();
    if (std::abs(std::sin(q[4])) < 0.05) continue;  // stay off the wrist singularity
    JointVector q_back;
    ASSERT_TRUE(k.Inverse(k.Forward(q), q, q_back));
    // Nearest to itself: the same configuration comes back.
    EXPECT_LT((q_back - q).cwiseAbs().maxCoeff(), 1e-7) << trial;
  }
}

TEST(Ur5eKinematics, UnreachablePoseHasNoSolution) {
  const Ur5eKinematics k;
  std::array<JointVector, 8> solutions;
  EXPECT_EQ(k.InverseAll(Ur5eKinematics::TopDownPose({2.0, 0.0, 0.1}, 0.0), solutions), 0);
  JointVector q;
  EXPECT_FALSE(k.Inverse(Ur5eKinematics::TopDownPose({2.0, 0.0, 0.1}, 0.0), JointVector::Zero(), q));
}

TEST(Ur5eKinematics, BranchFollowsContinuityAlongALine) {
  const Ur5eKinematics k(0.174);
  JointVector q_ref;
  q_ref << 0.0, -1.6, 1.6, -1.57, -1.57, 0.0;
  ASSERT_TRUE(k.Inverse(Ur5eKinematics::TopDownPose({0.35, -0.1, 0.1}, 0.0), q_ref, q_ref));
  for (int i = 1; i <= 100; ++i) {
    JointVector q;
    ASSERT_TRUE(k.Inverse(Ur5eKinematics::TopDownPose({0.35 + 0.003 * i, -0.1 + 0.002 * i, 0.1}, 0.0), q_ref, q));
    EXPECT_LT((q - q_ref).cwiseAbs().maxCoeff(), 0.05) << i;
    q_ref = q;
  }
}

TEST(Ur5eKinematics, JointLimitsExcludeSolutions) {
  Ur5eKinematics k(0.174);
  const Eigen::Isometry3d X = Ur5eKinematics::TopDownPose({0.5, 0.0, 0.1}, 0.0);
  JointVector q_ref;
  q_ref << 0.0, -1.6, 1.6, -1.57, -1.57, 0.0;
  JointVector q_free;
  ASSERT_TRUE(k.Inverse(X, q_ref, q_free));
  // Forbid the elbow sign of the free solution: the other elbow branch must come back.
  JointVector lo = JointVector::Constant(-2 * kPi);
  JointVector hi = JointVector::Constant(2 * kPi);
  if (q_free[2] > 0)
    hi[2] = 0.0;
  else
    lo[2] = 0.0;
  k.SetJointLimits(lo, hi);
  JointVector q_limited;
  ASSERT_TRUE(k.Inverse(X, q_ref, q_limited));
  EXPECT_LT(q_limited[2] * q_free[2], 0.0);
  EXPECT_LT(PoseError(k.Forward(q_limited), X), 1e-9);
}

}  // namespace
}  // namespace foresight::drivers
