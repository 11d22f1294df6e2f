// Safety before motion: every segment of a decision's motion is checked against the observed
// scene before it runs, and a refused one is never executed. 3-D checks with FCL of a Robotiq
// 2F-85-like gripper (two pads, two fingers, the body; sizes below) against the table and the
// observed objects as prisms of their footprints and measured heights.
//
// Rules: the pads may land on nothing (descents: the push's closed pads, a grasp's open ones);
// along a push line the pads push (they may touch what they push), but the fingers and the body
// above them touch nothing; a grasp's open pads come down beside the target, touching nothing. FCL's continuous checks
// take rigid motions only, so each segment is cut into intervals at most `step_m` long, and each
// part is checked as the box it sweeps over each interval.
//
// Frames: the world frame W of the planner; tool frame T at the middle of the pads' bottom edge,
// x the closing axis, z up here (heights above the table). Configure time and mission thread only
// (allocates).
#pragma once

#include "foresight/models/grasp_evaluator.hpp"
#include "foresight/models/push_model.hpp"
#include "foresight/models/world_state.hpp"

#include <string>

namespace foresight::rt {

struct GripperGeometry {
  double pad_thickness_m = 0.00635, pad_width_m = 0.022, pad_height_m = 0.0375;  // 2F-85 pads
  // The distal finger links above the pads, flush with them (the reference world's gripper has
  // the pads only; a wider finger would refuse grasps the pads' clearance allows).
  double finger_thickness_m = 0.00635, finger_width_m = 0.022, finger_height_m = 0.050;
  double body_x_m = 0.090, body_y_m = 0.065, body_height_m = 0.0865;  // up to the flange
};

struct SafetyConfig {
  GripperGeometry gripper{};
  double step_m = 0.002;  // sampling along a segment
};

struct SafetyVerdict {
  bool safe = true;
  std::string segment;  // "push descent", "push line", "grasp descent", ...
  std::string part;     // "pads", "fingers", "body"
  int object = -1;      // the object hit (index in the observed world)
  std::string Describe() const;  // "push line: the fingers would hit object 3 (0.212 m tall)"
  double object_height_m = 0.0;
};

class SafetyChecker {
 public:
  explicit SafetyChecker(const SafetyConfig& config = {}) : config_(config) {}

  // Descent from `safe_height_m` to the push height with closed pads, the push line, the lift.
  SafetyVerdict CheckPush(const models::PlanarWorld& world, const models::Push& push, double safe_height_m) const;
  // Descent of the pads opened to grasp.opening_m from `safe_height_m` to `grasp_height_m`.
  SafetyVerdict CheckGrasp(const models::PlanarWorld& world, const models::Grasp& grasp, double safe_height_m,
                           double grasp_height_m) const;

 private:
  SafetyConfig config_;
};

}  // namespace foresight::rt
