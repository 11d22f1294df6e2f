// Kinematics of a UR5e-geometry arm from its published DH parameters (standard DH, metres,
// radians): forward kinematics and the closed-form inverse with all eight branches, the branch
// chosen by continuity (nearest to a reference configuration, within joint limits).
// Frames: B robot base (z up), F flange, T tool centre point (F shifted along its z by the tool
// length). Pure and allocation-free; safe from any thread.
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>

#include <array>

namespace foresight::drivers {

using JointVector = Eigen::Matrix<double, 6, 1>;

// UR5e DH parameters (Universal Robots' published table).
struct Ur5eDh {
  static constexpr std::array<double, 6> d_m = {0.1625, 0.0, 0.0, 0.1333, 0.0997, 0.0996};
  static constexpr std::array<double, 6> a_m = {0.0, -0.425, -0.3922, 0.0, 0.0, 0.0};
  static constexpr std::array<double, 6> alpha_rad = {1.5707963267948966,  0.0, 0.0, 1.5707963267948966,
                                                      -1.5707963267948966, 0.0};
};

class Ur5eKinematics {
 public:
  // Joint limits default to +-2 pi on every joint (the UR5e's range).
  explicit Ur5eKinematics(double tool_length_m = 0.0);
  void SetJointLimits(const JointVector& min_rad, const JointVector& max_rad);
  const JointVector& min_position_rad() const { return min_rad_; }
  const JointVector& max_position_rad() const { return max_rad_; }
  double tool_length_m() const { return tool_length_m_; }

  // The DH frames 1 to 6 in B (frame i turns with joint i; its origin lies on joint i+1's axis,
  // its z along it; frame 6 is the flange, X_BF).
  std::array<Eigen::Isometry3d, 6> Frames(const JointVector& q_rad) const;
  Eigen::Isometry3d ForwardFlange(const JointVector& q_rad) const;  // X_BF
  Eigen::Isometry3d Forward(const JointVector& q_rad) const;        // X_BT

  // All closed-form solutions for the tool pose X_BT, each joint in (-pi, pi]; returns how many
  // (0 when out of reach). At a wrist singularity (sin q5 = 0) q6 is taken from `q6_hint_rad`.
  int InverseAll(const Eigen::Isometry3d& X_BT, std::array<JointVector, 8>& solutions, double q6_hint_rad = 0.0) const;
  // The solution nearest to `q_reference` (each joint moved by whole turns to the nearest
  // equivalent inside its limits); false when no solution is inside the limits.
  bool Inverse(const Eigen::Isometry3d& X_BT, const JointVector& q_reference, JointVector& q_out) const;

  // Tool pointing straight down at p_BT, rotated by yaw_rad about the base z axis.
  static Eigen::Isometry3d TopDownPose(const Eigen::Vector3d& p_BT, double yaw_rad);

 private:
  double tool_length_m_;
  JointVector min_rad_;
  JointVector max_rad_;
};

}  // namespace foresight::drivers
