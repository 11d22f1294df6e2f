// Safety before motion: every segment of a decision's motion is checked against the observed
// scene before it runs, and a refused one is never executed. 3-D checks with FCL of a Robotiq
// 2F-85-like gripper (two pads, two fingers, the body; sizes below) and of the UR5e's links
// (capsules) against the table and the observed objects as prisms of their footprints and
// measured heights.
//
// Rules: the pads may land on nothing (descents: the push's closed pads, a grasp's open ones);
// along a push line the pads push (they may touch what they push), but the fingers and the body
// above them touch nothing; a grasp's open pads come down beside the target, touching nothing. FCL's continuous checks
// take rigid motions only, so each segment is cut into intervals at most `step_m` long, and each
// part is checked as the box it sweeps over each interval.
// The arm (CheckArm) follows the joint set points the motion will run: at most `step_m` of tool
// travel and `step_rad` per joint between checked configurations, each link's capsule grown by
// the most any of its points moves between them. The links touch no object and stay above the
// table; on the segments marked so (the moves at home and the travel lines at the safe height)
// the gripper too touches nothing.
//
// Frames: the world frame W of the planner; tool frame T at the middle of the pads' bottom edge,
// x the closing axis, z up here (heights above the table); the arm's base frame B stands on the
// table (z = 0 in both). Configure time and mission thread only (allocates).
#pragma once

#include "foresight/drivers/ur5e_kinematics.hpp"
#include "foresight/models/grasp_evaluator.hpp"
#include "foresight/models/push_model.hpp"
#include "foresight/models/world_state.hpp"

#include <string>
#include <vector>

namespace foresight::rt {

struct GripperGeometry {
  double pad_thickness_m = 0.00635, pad_width_m = 0.022, pad_height_m = 0.0375;  // 2F-85 pads
  // The distal finger links above the pads, flush with them (the reference world's gripper has
  // the pads only; a wider finger would refuse grasps the pads' clearance allows).
  double finger_thickness_m = 0.00635, finger_width_m = 0.022, finger_height_m = 0.050;
  double body_x_m = 0.090, body_y_m = 0.065, body_height_m = 0.0865;  // up to the flange
};

// Capsule radii of the UR5e's links, around the lines between its joints (rt/src/safety.cpp
// places them). The link radii measured by hand in the ROS universal_robot description's UR5
// parameters, taken for the UR5e: the shoulder and elbow housings 0.060, which hold the upper
// arm's tube (0.054) and the forearm's (0.040) too, and the wrists 0.045.
struct ArmGeometry {
  double shoulder_radius_m = 0.060, upper_arm_radius_m = 0.060, elbow_radius_m = 0.060, forearm_radius_m = 0.060;
  double wrist_radius_m = 0.045;
  double table_clearance_m = 0.010;  // links and the gripper above the pads keep this off the table
};

struct SafetyConfig {
  GripperGeometry gripper{};
  ArmGeometry arm{};
  double step_m = 0.002;                        // sampling along a segment (tool travel)
  double step_rad = 0.5 * models::kPi / 180.0;  // ... and per joint along the arm's path
};

struct SafetyVerdict {
  bool safe = true;
  std::string segment;  // "push descent", "push line", "grasp descent", "travel", ...
  std::string part;     // "pads", "fingers", "body", "upper arm", "forearm", "wrist 1", ...
  int object = -1;      // the object hit (index in the observed world); -1: the table
  // "push line: the fingers would hit object 3 (0.212 m tall)", "travel: the forearm would hit the table"
  std::string Describe() const;
  double object_height_m = 0.0;
};

// The joint set points a motion will run, in order, each with its segment and the gripper's
// opening at that time.
struct ArmPath {
  struct Segment {
    std::string name;           // names the verdict
    bool gripper_free = false;  // the gripper, too, touches nothing here (else CheckPush/CheckGrasp judge it)
  };
  struct Sample {
    drivers::JointVector q_rad;
    int segment = 0;  // index in segments
    double opening_m = 0.0;
  };
  std::vector<Segment> segments;
  std::vector<Sample> samples;
};

class SafetyChecker {
 public:
  explicit SafetyChecker(const SafetyConfig& config = {}) : config_(config) {}

  // Descent from `safe_height_m` to the push height with closed pads, the push line, the lift.
  // With `predicted` (the push model's state of `world` after the push), the pads may touch only
  // the objects the model moves, and the lift is judged at their predicted poses; without it the
  // pads may push anything on the line.
  SafetyVerdict CheckPush(const models::PlanarWorld& world, const models::Push& push, double safe_height_m,
                          const models::PlanarState* predicted = nullptr) const;
  // Descent of the pads opened to grasp.opening_m from `safe_height_m` to `grasp_height_m`.
  SafetyVerdict CheckGrasp(const models::PlanarWorld& world, const models::Grasp& grasp, double safe_height_m,
                           double grasp_height_m) const;
  // The arm's links (and the gripper on gripper-free segments) along `path`; the arm's base
  // stands at X_WB in the world.
  SafetyVerdict CheckArm(const models::PlanarWorld& world, const drivers::Ur5eKinematics& kinematics,
                         const Eigen::Isometry3d& X_WB, const ArmPath& path) const;

 private:
  SafetyConfig config_;
};

}  // namespace foresight::rt
