// Motion primitives the planner's actions need (move above, descend, straight push line, lift,
// open/close the gripper, plus a plain joint move), turned into one joint set point per control
// cycle under joint velocity, acceleration and position limits.
//
// Joint moves follow a synchronised trapezoid (all joints arrive together). Cartesian moves go
// in a straight line with the tool orientation held, on a trapezoid in path length whose speed
// and acceleration are scaled down so that no joint exceeds its limits anywhere on the line
// (checked on samples when the segment starts). IK branches follow continuity.
//
// Enqueue and Step are RT-safe (fixed-capacity queue, no allocation, no exceptions). One thread.
#pragma once

#include "foresight/drivers/device_config.hpp"
#include "foresight/drivers/ur5e_kinematics.hpp"

#include <Eigen/Core>

#include <array>
#include <cstdint>

namespace foresight::drivers {

enum class PrimitiveKind : std::uint8_t {
  kMoveAbove,
  kDescend,
  kPushLine,
  kLift,
  kOpenGripper,
  kCloseGripper,
  kMoveJoints
};

struct Primitive {
  PrimitiveKind kind = PrimitiveKind::kMoveJoints;
  Eigen::Vector3d p_BT = Eigen::Vector3d::Zero();  // tool point target (base frame, m)
  double yaw_rad = 0.0;                            // kMoveAbove: gripper yaw about base z
  double speed_m_s = 0.0;                          // Cartesian moves; 0: the limit's default
  double opening_mm = 0.0;                         // kOpenGripper
  double force_n = 0.0;                            // kCloseGripper
  JointVector q_rad = JointVector::Zero();         // kMoveJoints

  static Primitive MoveAbove(double x_m, double y_m, double z_m, double yaw_rad);  // joint move, tool down
  static Primitive Descend(double z_m, double speed_m_s = 0.0);                    // straight down to z
  static Primitive PushLine(double x_m, double y_m, double speed_m_s = 0.0);       // straight, z held
  static Primitive Lift(double z_m, double speed_m_s = 0.0);                       // straight up to z
  static Primitive OpenGripper(double opening_mm);
  static Primitive CloseGripper(double force_n);
  static Primitive MoveJoints(const JointVector& q_rad);
};

struct MotionLimits {
  JointVector max_velocity_rad_s = JointVector::Constant(3.0);
  JointVector max_acceleration_rad_s2 = JointVector::Constant(8.0);
  JointVector min_position_rad = JointVector::Constant(-6.283185307179586);
  JointVector max_position_rad = JointVector::Constant(6.283185307179586);
  double max_speed_m_s = 0.25;  // Cartesian moves
  double max_accel_m_s2 = 1.0;
  double push_speed_m_s = 0.05;  // default for PushLine (quasi-static pushing)
};

// Limits of the six axes in the configuration (Cartesian limits keep their defaults).
MotionLimits MotionLimitsFromConfig(const DeviceConfig& config);

enum class MotionStatus : std::uint8_t {
  kIdle,         // queue empty, holding
  kMoving,       // a joint or Cartesian move is running
  kWaitGripper,  // a gripper primitive is running
  kFailed,       // a primitive was unreachable or broke a limit: holding, queue cleared
};

// kSingular: a Cartesian line passes a singularity (the inverse kinematics change branch, the
// joints would jump), so it is refused before it starts.
enum class MotionError : std::uint8_t { kNone, kUnreachable, kJointLimit, kSingular };

struct MotionOutput {
  JointVector q_rad = JointVector::Zero();  // the set point for this cycle
  MotionStatus status = MotionStatus::kIdle;
  bool gripper_command = false;  // true on the cycle a gripper primitive starts
  double opening_mm = 0.0;
  double force_n = 0.0;
  bool closing = false;  // the gripper command closes (force limit applies)
};

class MotionGenerator {
 public:
  static constexpr int kQueueCapacity = 16;
  static constexpr int kLineSamples = 32;

  // Keeps its own copy of `kinematics`, with the joint limits of `limits` applied to every IK.
  MotionGenerator(const Ur5eKinematics& kinematics, const MotionLimits& limits, double cycle_period_s);

  // Starts from this configuration (after activation, after a stop), clearing the queue.
  void Reset(const JointVector& q_rad);
  // Appends a primitive; false when the queue is full.
  bool Enqueue(const Primitive& primitive);
  // One cycle. `gripper_moving`: the gripper's own report, so gripper primitives end when it stops.
  MotionOutput Step(bool gripper_moving);

  bool idle() const { return queue_size_ == 0 && segment_ == Segment::kNone; }
  MotionError error() const { return error_; }
  const JointVector& setpoint_rad() const { return q_; }

 private:
  enum class Segment : std::uint8_t { kNone, kJoint, kLine, kGripper };
  bool StartNext(MotionOutput& out);
  bool StartJointMove(const JointVector& q_goal);
  bool StartLine(const Eigen::Vector3d& p_goal, double speed_m_s);
  void Fail(MotionError error);
  // Trapezoid in a scalar path coordinate: position at time t.
  static double TrapezoidPosition(double t_s, double distance, double v_max, double a_max);
  static double TrapezoidDuration(double distance, double v_max, double a_max);

  Ur5eKinematics kinematics_;
  MotionLimits limits_;
  double dt_s_;
  std::array<Primitive, kQueueCapacity> queue_{};
  int queue_head_ = 0;
  int queue_size_ = 0;
  Segment segment_ = Segment::kNone;
  MotionError error_ = MotionError::kNone;
  JointVector q_ = JointVector::Zero();
  // The running segment.
  JointVector q_start_ = JointVector::Zero();
  JointVector q_delta_ = JointVector::Zero();
  Eigen::Isometry3d X_start_ = Eigen::Isometry3d::Identity();
  Eigen::Vector3d line_direction_ = Eigen::Vector3d::Zero();
  double distance_ = 0.0;  // joint moves: 1 (normalised); lines: metres
  double v_max_ = 0.0;
  double a_max_ = 0.0;
  double duration_s_ = 0.0;
  double t_s_ = 0.0;
  int gripper_cycles_ = 0;
};

}  // namespace foresight::drivers
