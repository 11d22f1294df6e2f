// Stage 1: depth image -> point cloud in the world frame, restricted to the workspace volume.
//
// Input: an RgbdInput that passed CheckFrame. Output: PointCloud (structure of arrays) holding
// every valid depth pixel whose world point lies over the workspace with z in [z_min, z_max].
// Only the image rectangle that can see that volume is scanned (computed per frame from the
// camera, so a moving camera is fine). Buffers are sized at configure time for a full image.
#pragma once

#include <Eigen/Geometry>
#include <cstdint>
#include <vector>

#include "foresight/models/workspace.hpp"
#include "foresight/perception/rgbd_input.hpp"

namespace foresight::perception {

struct PointCloudConfig {
  double z_min_m = -0.02;  // world z below which points are dropped (table noise is kept)
  double z_max_m = 0.15;   // and above which (the arm, the gripper above the clutter)
};

struct PointCloud {
  std::vector<float> x_m, y_m, z_m;  // world frame W; capacity = configured pixel count
  std::vector<std::int32_t> pixel;   // v * width + u of each point (for its colour)
  int size = 0;
  Eigen::Isometry3d X_WC = Eigen::Isometry3d::Identity();  // the camera that saw them
  int roi_pixels = 0;                                      // pixels scanned (those that can see the workspace volume)
  int invalid_pixels = 0;                                  // of those, without a measurement (0, NaN, inf)
};

class PointCloudStage {
 public:
  // Throws std::invalid_argument naming the field when the configuration is unusable.
  PointCloudStage(const models::Workspace& workspace, int width_px, int height_px, const PointCloudConfig& config);

  PointCloud AllocateOutput() const;  // configure time

  // Run time: no allocation, no throw. `input` must have passed CheckFrame for this stage's size.
  void Calc(const RgbdInput& input, PointCloud* out) const;

 private:
  models::Workspace workspace_;
  int width_px_;
  int height_px_;
  PointCloudConfig config_;
};

}  // namespace foresight::perception
