#include "foresight/drivers/ur5e_kinematics.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <numbers>

namespace foresight::drivers {
namespace {

constexpr double kPi = std::numbers::pi;

// Standard DH link transform: Rz(theta) Tz(d) Tx(a) Rx(alpha).
Eigen::Isometry3d Link(int i, double theta) {
  const auto k = static_cast<std::size_t>(i);
  Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
  T.rotate(Eigen::AngleAxisd(theta, Eigen::Vector3d::UnitZ()));
  T.translate(Eigen::Vector3d(Ur5eDh::a_m[k], 0.0, Ur5eDh::d_m[k]));
  T.rotate(Eigen::AngleAxisd(Ur5eDh::alpha_rad[k], Eigen::Vector3d::UnitX()));
  return T;
}

double Wrap(double a) {
  a = std::remainder(a, 2.0 * kPi);
  return a <= -kPi ? a + 2.0 * kPi : a;
}

}  // namespace

Ur5eKinematics::Ur5eKinematics(double tool_length_m)
    : tool_length_m_(tool_length_m),
      min_rad_(JointVector::Constant(-2.0 * kPi)),
      max_rad_(JointVector::Constant(2.0 * kPi)) {}

void Ur5eKinematics::SetJointLimits(const JointVector& min_rad, const JointVector& max_rad) {
  min_rad_ = min_rad;
  max_rad_ = max_rad;
}

std::array<Eigen::Isometry3d, 6> Ur5eKinematics::Frames(const JointVector& q_rad) const {
  std::array<Eigen::Isometry3d, 6> X;
  Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
  for (int i = 0; i < 6; ++i) X[static_cast<std::size_t>(i)] = T = T * Link(i, q_rad[i]);
  return X;
}

Eigen::Isometry3d Ur5eKinematics::ForwardFlange(const JointVector& q_rad) const { return Frames(q_rad)[5]; }

Eigen::Isometry3d Ur5eKinematics::Forward(const JointVector& q_rad) const {
  return ForwardFlange(q_rad) * Eigen::Translation3d(0.0, 0.0, tool_length_m_);
}

Eigen::Isometry3d Ur5eKinematics::TopDownPose(const Eigen::Vector3d& p_BT, double yaw_rad) {
  Eigen::Isometry3d X = Eigen::Isometry3d::Identity();
  X.translate(p_BT);
  X.rotate(Eigen::AngleAxisd(yaw_rad, Eigen::Vector3d::UnitZ()) * Eigen::AngleAxisd(kPi, Eigen::Vector3d::UnitX()));
  return X;
}

int Ur5eKinematics::InverseAll(const Eigen::Isometry3d& X_BT, std::array<JointVector, 8>& solutions,
                               double q6_hint_rad) const {
  const auto& d = Ur5eDh::d_m;
  const auto& a = Ur5eDh::a_m;
  const Eigen::Isometry3d T06 = X_BT * Eigen::Translation3d(0.0, 0.0, -tool_length_m_);
  const Eigen::Matrix3d R = T06.linear();
  const Eigen::Vector3d p06 = T06.translation();
  // q1: the wrist centre (frame 5 origin) sits d4 off the arm plane.
  const Eigen::Vector3d p05 = p06 - d[5] * R.col(2);
  const double r = std::hypot(p05.x(), p05.y());
  if (r < std::abs(d[3])) return 0;
  const double psi = std::atan2(p05.y(), p05.x());
  const double phi = std::acos(d[3] / r);
  int count = 0;
  for (int s1 = 0; s1 < 2; ++s1) {
    const double q1 = psi + (s1 == 0 ? phi : -phi) + kPi / 2.0;
    const double c1 = std::cos(q1);
    const double sn1 = std::sin(q1);
    // q5 from the flange position across the arm plane.
    const double c5 = (p06.x() * sn1 - p06.y() * c1 - d[3]) / d[5];
    if (std::abs(c5) > 1.0 + 1e-9) continue;
    const double q5_abs = std::acos(std::clamp(c5, -1.0, 1.0));
    for (int s5 = 0; s5 < 2; ++s5) {
      const double q5 = s5 == 0 ? q5_abs : -q5_abs;
      const double sn5 = std::sin(q5);
      // q6 from the flange axes seen against joint 2's axis; free at the wrist singularity.
      double q6 = q6_hint_rad;
      if (std::abs(sn5) > 1e-9) {
        q6 = std::atan2((-R(0, 1) * sn1 + R(1, 1) * c1) / sn5, (R(0, 0) * sn1 - R(1, 0) * c1) / sn5);
      }
      // The planar 2R chain (joints 2, 3) reaching frame 4, expressed in frame 1.
      const Eigen::Isometry3d T14 = Link(0, q1).inverse() * T06 * Link(5, q6).inverse() * Link(4, q5).inverse();
      const double px = T14.translation().x();
      const double py = T14.translation().y();
      const double c3 = (px * px + py * py - a[1] * a[1] - a[2] * a[2]) / (2.0 * a[1] * a[2]);
      if (std::abs(c3) > 1.0 + 1e-9) continue;
      const double q3_abs = std::acos(std::clamp(c3, -1.0, 1.0));
      for (int s3 = 0; s3 < 2; ++s3) {
        const double q3 = s3 == 0 ? q3_abs : -q3_abs;
        const double q2 = std::atan2(py, px) - std::atan2(a[2] * std::sin(q3), a[1] + a[2] * std::cos(q3));
        const Eigen::Isometry3d T34 = (Link(1, q2) * Link(2, q3)).inverse() * T14;
        const double q4 = std::atan2(T34.linear()(1, 0), T34.linear()(0, 0));
        JointVector q;
        q << Wrap(q1), Wrap(q2), Wrap(q3), Wrap(q4), Wrap(q5), Wrap(q6);
        solutions[static_cast<std::size_t>(count++)] = q;
      }
    }
  }
  return count;
}

bool Ur5eKinematics::Inverse(const Eigen::Isometry3d& X_BT, const JointVector& q_reference, JointVector& q_out) const {
  std::array<JointVector, 8> solutions;
  const int count = InverseAll(X_BT, solutions, q_reference[5]);
  double best = std::numeric_limits<double>::infinity();
  for (int k = 0; k < count; ++k) {
    JointVector q = solutions[static_cast<std::size_t>(k)];
    bool inside = true;
    // Each joint: the equivalent angle (whole turns) nearest the reference, inside the limits.
    for (int j = 0; j < 6 && inside; ++j) {
      double v = q_reference[j] + Wrap(q[j] - q_reference[j]);
      if (v > max_rad_[j]) v -= 2.0 * kPi;
      if (v < min_rad_[j]) v += 2.0 * kPi;
      inside = v >= min_rad_[j] && v <= max_rad_[j];
      q[j] = v;
    }
    if (!inside) continue;
    const double distance = (q - q_reference).squaredNorm();
    if (distance < best) {
      best = distance;
      q_out = q;
    }
  }
  return std::isfinite(best);
}

}  // namespace foresight::drivers
