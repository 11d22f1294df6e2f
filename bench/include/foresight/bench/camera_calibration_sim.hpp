// The camera calibration in simulation: the reference camera displaced on its mount renders a
// flat marker plate that the arm holds at known points over the workspace; perception's
// calibration (perception/camera_calibration.hpp) recovers the camera pose from those frames
// alone. Used by `foresight calibrate-camera --sim` and `bench perception`.
#pragma once

#include "foresight/models/camera_model.hpp"
#include "foresight/perception/camera_calibration.hpp"

#include <opencv2/core.hpp>

#include <cstdint>
#include <vector>

namespace foresight::bench {

struct SimCalibrationOptions {
  double offset_mm = 5.0;  // the true camera's displacement from the configured one, random direction
  double tilt_deg = 1.0;   // and its turn about a random axis through its centre
  std::uint64_t seed = 1;  // the displacement's directions and the depth noise
  bool noise = true;       // the D435-like depth noise
};

struct SimCalibrationResult {
  models::CameraModel configured, truth, estimated;
  perception::CameraPoseFit fit;
  int points = 0;
  std::vector<cv::Mat> depth_frames;          // CV_16UC1, one per marker point, as the camera gave them
  std::vector<Eigen::Vector3d> marker_top_W;  // the plate's top centre in each frame
  double position_error_mm = 0.0;             // of the estimated camera centre against the true one
  double rotation_error_deg = 0.0;
  double configured_position_error_mm = 0.0, configured_rotation_error_deg = 0.0;  // before calibration
};

// Nine marker poses (a 3 x 3 grid over the workspace, alternately 80 and 140 mm above the table).
SimCalibrationResult RunSimulatedCameraCalibration(const SimCalibrationOptions& options);

}  // namespace foresight::bench
