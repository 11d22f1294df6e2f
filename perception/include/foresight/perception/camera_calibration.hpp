// Camera pose calibration from a marker placed by the arm at points known in the world frame:
// a flat plate held by the gripper above the empty table (docs/perception.md, calibration). Each
// frame gives the plate's centre in the camera frame from depth (FindMarker); three or more such
// points not on one line give X_WC by least squares (Umeyama), and the fit with a free scale
// measures the depth scale error. Configure-time work: allocates, may throw.
#pragma once

#include <Eigen/Geometry>

#include <span>
#include <stdexcept>
#include <string>

#include "foresight/perception/rgbd_input.hpp"

namespace foresight::perception {

class CalibrationError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

struct MarkerConfig {
  double min_above_table_m = 0.03;  // marker pixels are this much nearer than the frame's median depth
  int min_pixels = 30;              // fewer: no marker in the frame
};

// The marker's visible top in the camera frame: the mean of its back-projected pixels (a flat
// plate seen from above shows almost only its top). Throws CalibrationError naming the frame
// when it holds no marker.
Eigen::Vector3d FindMarker(const RgbdInput& frame, const std::string& name, const MarkerConfig& config = {});

struct CameraPoseFit {
  Eigen::Isometry3d X_WC = Eigen::Isometry3d::Identity();
  double rms_residual_m = 0.0;  // of the points after the fit
  double max_residual_m = 0.0;
  // The scale on camera-frame distances that fits best: 1 when the depth unit is right, > 1 when
  // the camera measures distances too short.
  double depth_scale = 1.0;
};

// X_WC such that p_W[i] ~ X_WC * p_C[i]. Throws CalibrationError when there are fewer than three
// points, the counts differ or the points (nearly) lie on a line.
CameraPoseFit FitCameraPose(std::span<const Eigen::Vector3d> p_C, std::span<const Eigen::Vector3d> p_W);

}  // namespace foresight::perception
