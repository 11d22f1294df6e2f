// The reference world: a Bullet rigid-body simulation of the published setup
// (docs/published-setup.md), the judge every model and plan is measured against. Objects are Bullet
// primitives where the shape allows (boxes, cylinders, compounds of boxes), convex hulls otherwise.
// A floating kinematic wrist carries a Robotiq 2F-85-like pair of finger pads for two primitives: a
// straight push with the closed gripper and a top-down grasp.
//
// Determinism: every primitive and Restore() start from a freshly built Bullet world holding
// exactly the saved state, so an outcome is a pure function of (state, command, config).
// Not thread-safe: one world per thread.
#pragma once

#include "foresight/models/push.hpp"
#include "foresight/models/workspace.hpp"
#include "foresight/sim_hil/scenario.hpp"

#include <Eigen/Geometry>

#include <array>
#include <cstdint>
#include <memory>
#include <optional>
#include <string>
#include <vector>

namespace foresight::sim_hil {

// Robotiq 2F-85 finger pad (robotiq_2f_85.urdf): 22 mm wide, 6.35 mm thick along the closing
// axis, 37.5 mm tall. Pad frame: x along the closing axis.
inline const Eigen::Vector3d kFingerPadHalfExtents_m{0.003175, 0.011, 0.01875};
inline constexpr double kGripperMaxOpening_m = 0.085;

struct WorldConfig {
  double time_step_s = 1.0 / 480.0;
  int solver_iterations = 50;
  double gravity_mps2 = 9.8;
  double table_friction = 1.1;   // Bullet multiplies: block-table 0.55
  double finger_friction = 1.0;  // block-finger 0.5
  // Robustness trials: every block's own friction coefficient and mass are scaled by these.
  double block_friction_scale = 1.0;
  double block_mass_scale = 1.0;
  // Settling (published): until every linear speed is below this, at most settle_max_s.
  double settle_speed_mps = 0.005;
  double settle_angular_speed_radps = 0.05;
  double settle_max_s = 2.0;
  double push_speed_mps = 0.05;  // quasi-static (docs/published-setup.md, simulating the gripper)
  double grasp_close_speed_mps = 0.05;
  double grasp_force_n = 40.0;    // per pad, motor force limit
  double grasp_height_m = 0.005;  // finger-pad bottom above the table during a grasp
  double lift_height_m = 0.2;
  double lift_speed_mps = 0.2;
  double max_push_length_m = 0.15;
  // Every object collides as if this much larger on every side (a 45 mm cube as a 47 mm one at
  // 1 mm), as PyBullet's mesh hulls do with their collision margin: the published scenes were
  // settled that way, so their neighbours touch only with it (docs/reference-world.md). Rendering
  // keeps the true dimensions. In [0, kMaxCollisionMargin_m].
  double collision_margin_m = 0.0;
  models::Workspace workspace{};
};
inline constexpr double kMaxCollisionMargin_m = 0.005;

// Start-pose perturbation of a trial (docs/benchmark-protocol.md, trial k): every object's x, y
// and yaw get independent Gaussian noise from a generator seeded with `seed`, before settling.
struct Perturbation {
  std::uint64_t seed = 0;
  double position_sigma_m = 0.001;
  double yaw_sigma_rad = 0.017453292519943295;  // 1 degree
};

// One body's dynamic state. The orientation is kept as Bullet's own basis matrix, so that a
// save/restore round trip is exact (a quaternion round trip is not).
struct BodyState {
  Eigen::Vector3d p_W = Eigen::Vector3d::Zero();
  Eigen::Matrix3d R_WB = Eigen::Matrix3d::Identity();
  Eigen::Vector3d v_W = Eigen::Vector3d::Zero();
  Eigen::Vector3d w_W = Eigen::Vector3d::Zero();
};

// The complete state of the world between primitives: a plain value, cheap to copy.
struct WorldState {
  std::vector<BodyState> objects;
  std::vector<std::uint8_t> removed;  // 1: taken out of the scene (a retrieved target)
  double time_s = 0.0;
};

// An object's pose as reported to users: full 3-D and the planar yaw (ZYX Euler yaw).
struct ObjectPose {
  Eigen::Vector3d p_W = Eigen::Vector3d::Zero();
  Eigen::Quaterniond q_WB = Eigen::Quaterniond::Identity();
  double yaw_rad = 0.0;
};

struct GraspCommand {
  Eigen::Vector2d center_W = Eigen::Vector2d::Zero();  // midpoint between the pads, m
  double yaw_rad = 0.0;                                // direction of the closing axis (from one pad to the other)
  double opening_m = kGripperMaxOpening_m;             // pad gap the fingers open to before descending
};

enum class ActionStatus : std::uint8_t {
  kDone,              // the primitive ran
  kBlockedOnDescent,  // the gripper would hit an object on its way down; nothing moved
  kInvalid,           // the command was out of range (see message); nothing moved
};

struct ActionReport {
  ActionStatus status = ActionStatus::kDone;
  std::string message;              // for kInvalid and kBlockedOnDescent
  std::vector<int> moved;           // objects displaced > 2 mm or rotated > 2 degrees
  std::vector<int> blocking;        // for kBlockedOnDescent: objects under the gripper
  std::vector<int> left_workspace;  // objects whose centre ended outside the workspace
  std::vector<int> tipped;          // objects whose up axis turned by more than 20 degrees
  std::vector<ObjectPose> final_poses;
  double sim_time_s = 0.0;  // simulated duration of the primitive
};

// Pose of one finger pad (a 22 x 6.35 x 37.5 mm box; closing axis = its local x).
struct PadPose {
  Eigen::Vector3d p_W = Eigen::Vector3d::Zero();
  Eigen::Quaterniond q_WB = Eigen::Quaterniond::Identity();
};

struct GraspReport : ActionReport {
  bool success = false;        // the target is held between both pads after the lift
  bool target_lifted = false;  // the target rose by at least half the lift height
  bool contact_left = false;   // target touching each pad after the lift
  bool contact_right = false;
  double opening_m = 0.0;  // pad gap when the closing stopped
  // At the top of the lift, for pictures: every object and both pads.
  std::vector<ObjectPose> lifted_poses;
  std::array<PadPose, 2> lifted_pads{};
};

// The controller-driven gripper (arm mode). Tool frame T: origin at the middle of the pads' bottom
// edge, x the closing axis, z pointing down into the table (drivers::Ur5eKinematics::TopDownPose).
struct ArmGripperCommand {
  Eigen::Isometry3d X_WT = Eigen::Isometry3d::Identity();
  double opening_m = kGripperMaxOpening_m;  // pad gap the fingers move to
  double force_n = 40.0;                    // per pad: the fingers stop on anything that resists more
};

struct ArmGripperState {
  double opening_m = 0.0;                          // actual pad gap
  bool target_left = false, target_right = false;  // the target touches each pad
};

class ReferenceWorld {
 public:
  // A successful grasp removes the target from the scene (the robot holds it); removed objects
  // are no longer simulated and keep their last pose.
  bool removed(int object) const;

  // Loads the scene, places objects one at a time (perturbed if asked) and settles each. Throws
  // std::invalid_argument when config.collision_margin_m is out of range.
  explicit ReferenceWorld(const Scenario& scenario, const WorldConfig& config = {},
                          const std::optional<Perturbation>& perturbation = std::nullopt);
  ~ReferenceWorld();
  ReferenceWorld(const ReferenceWorld&) = delete;
  ReferenceWorld& operator=(const ReferenceWorld&) = delete;

  const Scenario& scenario() const { return scenario_; }
  const WorldConfig& config() const { return config_; }
  int num_objects() const { return static_cast<int>(scenario_.objects.size()); }
  int target_index() const { return 0; }

  ObjectPose Pose(int object) const;
  std::vector<ObjectPose> Poses() const;

  WorldState Save() const;
  void Restore(const WorldState& state);

  // Gives every object's x, y and yaw Gaussian noise (no settling); used by ensemble runs.
  void PerturbPoses(const Perturbation& perturbation);

  // A straight push with the closed pads; kInvalid unless command.length_m is in
  // (0, config().max_push_length_m] and command.height_m (the pad bottom) in [0, 0.1] m.
  ActionReport Push(const models::Push& command);
  GraspReport Grasp(const GraspCommand& command);
  // Steps until every object is at rest (or settle_max_s); returns simulated seconds.
  double Settle();

  // Objects overlapping the closed-gripper pads at `command`'s start, from its height up to
  // above every object (the descent path). Empty when the descent is clear.
  std::vector<int> PushDescentBlockers(const models::Push& command) const;

  // Arm mode: a kinematic wrist that follows the commanded tool pose every step and two pads on
  // force-limited sliders that follow the commanded opening (at most 0.2 m/s), so that contacts
  // come from the controller's motions. Attach places it at `start` (open, away from objects);
  // StepArm advances the world by one time step; Detach removes it. Push, Grasp and Restore
  // detach it first.
  void AttachArmGripper(const ArmGripperCommand& start);
  ArmGripperState StepArm(const ArmGripperCommand& command);
  void DetachArmGripper();
  bool arm_attached() const;

 private:
  struct Impl;
  Scenario scenario_;
  WorldConfig config_;
  std::unique_ptr<Impl> impl_;
};

// Rotation from fixed-axis roll-pitch-yaw, R = Rz(yaw) Ry(pitch) Rx(roll).
Eigen::Quaterniond QuaternionFromRpy(const Eigen::Vector3d& rpy_rad);

}  // namespace foresight::sim_hil
