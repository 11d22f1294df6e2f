// A straight push by the closed gripper: the one push command the models predict, the planner
// chooses, the controller drives and the reference world simulates. World frame W: robot base,
// z up, metres.
#pragma once

#include "foresight/models/geometry.hpp"

#include <cmath>

namespace foresight::models {

// The pusher centre starts at start_W (where the closed fingers descend) and moves length_m along
// direction_rad in the table plane, its bottom height_m above the table. Objects lower than
// height_m pass under it.
struct Push {
  Vec2 start_W = Vec2::Zero();
  double direction_rad = 0.0;
  double length_m = 0.074;
  double height_m = 0.01;

  Vec2 Direction() const { return {std::cos(direction_rad), std::sin(direction_rad)}; }
  Vec2 End() const { return start_W + length_m * Direction(); }
};

}  // namespace foresight::models
