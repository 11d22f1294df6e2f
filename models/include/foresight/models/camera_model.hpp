// The pinhole camera every module shares: perception reads frames through it, the simulated
// camera renders with it. Camera frame C: x right, y down, z forward (optical axis); world frame W:
// robot base, z up, metres.
#pragma once

#include <Eigen/Geometry>

namespace foresight::models {

// Pinhole camera (no distortion), its depth unit and its pose in the world.
struct CameraModel {
  int width_px = 640;
  int height_px = 480;
  double fx_px = 615.0;
  double fy_px = 615.0;
  double cx_px = 319.5;
  double cy_px = 239.5;
  double depth_unit_m = 0.001;  // metres per Z16 count (a D435 reports its own depth scale)
  Eigen::Isometry3d X_WC = Eigen::Isometry3d::Identity();
};

}  // namespace foresight::models
