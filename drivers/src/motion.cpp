#include "foresight/drivers/motion.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

namespace foresight::drivers {
namespace {

// Margin on the sampled joint-rate bound for Cartesian lines (covers the curvature term).
constexpr double kLineMargin = 0.8;
// Between two of a line's samples (at most a few mm apart) no joint turns this much except across
// a singularity, where the nearest inverse-kinematics solution switches branch.
constexpr double kMaxJointStepPerSample_rad = 0.2;
constexpr int kGripperMinCycles = 3;

}  // namespace

Primitive Primitive::MoveAbove(double x_m, double y_m, double z_m, double yaw_rad) {
  Primitive p;
  p.kind = PrimitiveKind::kMoveAbove;
  p.p_BT = Eigen::Vector3d(x_m, y_m, z_m);
  p.yaw_rad = yaw_rad;
  return p;
}

Primitive Primitive::Descend(double z_m, double speed_m_s) {
  Primitive p;
  p.kind = PrimitiveKind::kDescend;
  p.p_BT.z() = z_m;
  p.speed_m_s = speed_m_s;
  return p;
}

Primitive Primitive::PushLine(double x_m, double y_m, double speed_m_s) {
  Primitive p;
  p.kind = PrimitiveKind::kPushLine;
  p.p_BT = Eigen::Vector3d(x_m, y_m, 0.0);
  p.speed_m_s = speed_m_s;
  return p;
}

Primitive Primitive::Lift(double z_m, double speed_m_s) {
  Primitive p;
  p.kind = PrimitiveKind::kLift;
  p.p_BT.z() = z_m;
  p.speed_m_s = speed_m_s;
  return p;
}

Primitive Primitive::OpenGripper(double opening_mm) {
  Primitive p;
  p.kind = PrimitiveKind::kOpenGripper;
  p.opening_mm = opening_mm;
  return p;
}

Primitive Primitive::CloseGripper(double force_n) {
  Primitive p;
  p.kind = PrimitiveKind::kCloseGripper;
  p.force_n = force_n;
  return p;
}

Primitive Primitive::MoveJoints(const JointVector& q_rad) {
  Primitive p;
  p.kind = PrimitiveKind::kMoveJoints;
  p.q_rad = q_rad;
  return p;
}

MotionLimits MotionLimitsFromConfig(const DeviceConfig& config) {
  MotionLimits limits;
  for (int j = 0; j < kArmJoints; ++j) {
    const AxisConfig& a = config.nodes[static_cast<std::size_t>(config.AxisNode(j))].axis;
    limits.max_velocity_rad_s[j] = a.max_velocity_rad_s;
    limits.max_acceleration_rad_s2[j] = a.max_acceleration_rad_s2;
    limits.min_position_rad[j] = a.min_position_rad;
    limits.max_position_rad[j] = a.max_position_rad;
  }
  return limits;
}

MotionGenerator::MotionGenerator(const Ur5eKinematics& kinematics, const MotionLimits& limits, double cycle_period_s)
    : kinematics_(kinematics), limits_(limits), dt_s_(cycle_period_s) {
  kinematics_.SetJointLimits(limits.min_position_rad, limits.max_position_rad);
}

void MotionGenerator::Reset(const JointVector& q_rad) {
  q_ = q_rad;
  queue_head_ = 0;
  queue_size_ = 0;
  segment_ = Segment::kNone;
  error_ = MotionError::kNone;
}

bool MotionGenerator::Enqueue(const Primitive& primitive) {
  if (queue_size_ == kQueueCapacity) return false;
  queue_[static_cast<std::size_t>((queue_head_ + queue_size_) % kQueueCapacity)] = primitive;
  ++queue_size_;
  return true;
}

void MotionGenerator::Fail(MotionError error) {
  error_ = error;
  segment_ = Segment::kNone;
  queue_size_ = 0;
}

double MotionGenerator::TrapezoidDuration(double distance, double v_max, double a_max) {
  if (distance <= 0.0) return 0.0;
  const double t_acc = v_max / a_max;
  const double d_acc = 0.5 * v_max * t_acc;
  if (2.0 * d_acc >= distance) return 2.0 * std::sqrt(distance / a_max);
  return 2.0 * t_acc + (distance - 2.0 * d_acc) / v_max;
}

double MotionGenerator::TrapezoidPosition(double t_s, double distance, double v_max, double a_max) {
  const double total = TrapezoidDuration(distance, v_max, a_max);
  if (t_s >= total) return distance;
  const double v_peak = std::min(v_max, std::sqrt(distance * a_max));
  const double t_acc = v_peak / a_max;
  if (t_s <= t_acc) return 0.5 * a_max * t_s * t_s;
  if (t_s <= total - t_acc) return 0.5 * v_peak * t_acc + v_peak * (t_s - t_acc);
  const double t_left = total - t_s;
  return distance - 0.5 * a_max * t_left * t_left;
}

bool MotionGenerator::StartJointMove(const JointVector& q_goal) {
  for (int j = 0; j < 6; ++j) {
    if (q_goal[j] < limits_.min_position_rad[j] || q_goal[j] > limits_.max_position_rad[j]) {
      Fail(MotionError::kJointLimit);
      return false;
    }
  }
  // One normalised trapezoid for all joints: the slowest joint sets the pace.
  q_start_ = q_;
  q_delta_ = q_goal - q_;
  v_max_ = std::numeric_limits<double>::infinity();
  a_max_ = std::numeric_limits<double>::infinity();
  for (int j = 0; j < 6; ++j) {
    const double delta = std::abs(q_delta_[j]);
    if (delta < 1e-12) continue;
    v_max_ = std::min(v_max_, limits_.max_velocity_rad_s[j] / delta);
    a_max_ = std::min(a_max_, limits_.max_acceleration_rad_s2[j] / delta);
  }
  distance_ = std::isfinite(v_max_) ? 1.0 : 0.0;
  duration_s_ = distance_ > 0.0 ? TrapezoidDuration(distance_, v_max_, a_max_) : 0.0;
  t_s_ = 0.0;
  segment_ = Segment::kJoint;
  return true;
}

bool MotionGenerator::StartLine(const Eigen::Vector3d& p_goal, double speed_m_s) {
  X_start_ = kinematics_.Forward(q_);
  const Eigen::Vector3d delta = p_goal - X_start_.translation();
  distance_ = delta.norm();
  line_direction_ = distance_ > 1e-12 ? Eigen::Vector3d(delta / distance_) : Eigen::Vector3d::Zero();
  // An end out of reach says so, before the samples meet the boundary's singularity on the way.
  Eigen::Isometry3d X_goal = X_start_;
  X_goal.translation() = p_goal;
  JointVector q_goal;
  if (!kinematics_.Inverse(X_goal, q_, q_goal)) {
    Fail(MotionError::kUnreachable);
    return false;
  }
  // Sample the line: every point must be reachable, and the steepest joint rate bounds the pace.
  JointVector q_prev = q_;
  JointVector max_rate = JointVector::Zero();
  const double ds = distance_ / kLineSamples;
  for (int k = 1; k <= kLineSamples && distance_ > 1e-12; ++k) {
    Eigen::Isometry3d X = X_start_;
    X.translation() = X_start_.translation() + line_direction_ * (ds * k);
    JointVector q;
    if (!kinematics_.Inverse(X, q_prev, q)) {
      Fail(MotionError::kUnreachable);
      return false;
    }
    if (((q - q_prev).cwiseAbs().array() > kMaxJointStepPerSample_rad).any()) {
      Fail(MotionError::kSingular);
      return false;
    }
    max_rate = max_rate.cwiseMax((q - q_prev).cwiseAbs() / ds);
    q_prev = q;
  }
  v_max_ = speed_m_s;
  a_max_ = limits_.max_accel_m_s2;
  for (int j = 0; j < 6; ++j) {
    if (max_rate[j] < 1e-9) continue;
    v_max_ = std::min(v_max_, kLineMargin * limits_.max_velocity_rad_s[j] / max_rate[j]);
    a_max_ = std::min(a_max_, kLineMargin * limits_.max_acceleration_rad_s2[j] / max_rate[j]);
  }
  duration_s_ = TrapezoidDuration(distance_, v_max_, a_max_);
  t_s_ = 0.0;
  segment_ = Segment::kLine;
  return true;
}

bool MotionGenerator::StartNext(MotionOutput& out) {
  if (queue_size_ == 0) return false;
  const Primitive p = queue_[static_cast<std::size_t>(queue_head_)];
  queue_head_ = (queue_head_ + 1) % kQueueCapacity;
  --queue_size_;
  const Eigen::Vector3d p_now = kinematics_.Forward(q_).translation();
  const double speed = p.speed_m_s > 0.0 ? std::min(p.speed_m_s, limits_.max_speed_m_s) : limits_.max_speed_m_s;
  switch (p.kind) {
    case PrimitiveKind::kMoveAbove: {
      JointVector q_goal;
      if (!kinematics_.Inverse(Ur5eKinematics::TopDownPose(p.p_BT, p.yaw_rad), q_, q_goal)) {
        Fail(MotionError::kUnreachable);
        return false;
      }
      return StartJointMove(q_goal);
    }
    case PrimitiveKind::kMoveJoints:
      return StartJointMove(p.q_rad);
    case PrimitiveKind::kDescend:
    case PrimitiveKind::kLift:
      return StartLine(Eigen::Vector3d(p_now.x(), p_now.y(), p.p_BT.z()), speed);
    case PrimitiveKind::kPushLine: {
      const double push = p.speed_m_s > 0.0 ? std::min(p.speed_m_s, limits_.max_speed_m_s) : limits_.push_speed_m_s;
      return StartLine(Eigen::Vector3d(p.p_BT.x(), p.p_BT.y(), p_now.z()), push);
    }
    case PrimitiveKind::kOpenGripper:
    case PrimitiveKind::kCloseGripper:
      out.gripper_command = true;
      out.closing = p.kind == PrimitiveKind::kCloseGripper;
      out.opening_mm = out.closing ? 0.0 : p.opening_mm;
      out.force_n = p.force_n;
      gripper_cycles_ = 0;
      segment_ = Segment::kGripper;
      return true;
  }
  return false;
}

MotionOutput MotionGenerator::Step(bool gripper_moving) {
  MotionOutput out;
  if (segment_ == Segment::kNone && error_ == MotionError::kNone) StartNext(out);
  switch (segment_) {
    case Segment::kNone:
      break;
    case Segment::kJoint: {
      t_s_ += dt_s_;
      const double s = distance_ > 0.0 ? TrapezoidPosition(t_s_, distance_, v_max_, a_max_) : 1.0;
      q_ = q_start_ + s * q_delta_;
      if (t_s_ >= duration_s_) segment_ = Segment::kNone;
      break;
    }
    case Segment::kLine: {
      t_s_ += dt_s_;
      Eigen::Isometry3d X = X_start_;
      X.translation() = X_start_.translation() + line_direction_ * TrapezoidPosition(t_s_, distance_, v_max_, a_max_);
      JointVector q;
      if (!kinematics_.Inverse(X, q_, q)) {
        Fail(MotionError::kUnreachable);
        break;
      }
      q_ = q;
      if (t_s_ >= duration_s_) segment_ = Segment::kNone;
      break;
    }
    case Segment::kGripper:
      ++gripper_cycles_;
      if (gripper_cycles_ >= kGripperMinCycles && !gripper_moving) segment_ = Segment::kNone;
      break;
  }
  out.q_rad = q_;
  if (error_ != MotionError::kNone) {
    out.status = MotionStatus::kFailed;
  } else if (segment_ == Segment::kGripper) {
    out.status = MotionStatus::kWaitGripper;
  } else if (segment_ == Segment::kNone && queue_size_ == 0) {
    out.status = MotionStatus::kIdle;
  } else {
    out.status = MotionStatus::kMoving;
  }
  return out;
}

}  // namespace foresight::drivers
