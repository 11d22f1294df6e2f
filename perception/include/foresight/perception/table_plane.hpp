// Stage 1b: point cloud -> the table plane as this frame sees it, and from it the camera's tilt
// and height against its configured pose (the camera self-check).
//
// Input: the PointCloud in W, computed with the configured camera pose. Output: TablePlane. The
// table is the lowest large near-level plane: RANSAC (a fixed seed, so a frame always gives the
// same answer) over points drawn evenly from the cloud, among planes within max_tilt_deg of
// level with at most max_below_fraction of the points clearly below them (which rules out the
// tops of a packed layer of blocks), refined by least squares on its inliers. A configured pose
// that is right sees the table as z = 0. The plane says nothing of the camera's x, y and yaw.
#pragma once

#include <Eigen/Geometry>

#include "foresight/perception/point_cloud.hpp"

namespace foresight::perception {

struct TablePlaneConfig {
  bool enabled = true;
  int max_samples = 2048;            // points drawn evenly from the cloud
  int iterations = 96;               // RANSAC hypotheses
  double inlier_band_m = 0.005;      // |distance| of a point on the table (depth noise: sigma ~1.8 mm at 0.8 m)
  double below_m = 0.008;            // a point this far under a plane is below it
  double max_below_fraction = 0.03;  // planes with more points below are not the table
  double min_inlier_fraction = 0.1;  // of the samples, for a plane to count as found
  double max_tilt_deg = 6.0;         // steeper planes are not the table
  double max_height_m = 0.02;        // nor planes further from z = 0 under the camera (the tops of a pack)
  // Beyond these the frame is reported degraded (a camera that moved on its mount).
  double warn_tilt_deg = 0.3;
  double warn_height_m = 0.003;
  // Re-project the frame with the camera corrected so that the fitted table is z = 0: turned
  // about its own centre (a camera tilted on its mount) and moved vertically; x, y, yaw kept.
  bool correct = false;
};

struct TablePlane {
  bool found = false;
  Eigen::Vector3d normal_W = Eigen::Vector3d::UnitZ();  // unit, pointing up
  Eigen::Vector3d point_W = Eigen::Vector3d::Zero();    // on the plane, under the camera's optical axis
  double tilt_deg = 0.0;  // between the fitted normal and W's z: the camera's roll and pitch error
  // point_W's z: > 0 when the table looks nearer than the configured pose says (the camera sits
  // lower than configured), < 0 when further.
  double table_height_m = 0.0;
  int samples = 0;  // points drawn
  int inliers = 0;  // of them, on the fitted plane
  bool beyond_warning = false;
  // The camera pose that sees this table as z = 0 (meaningful when found).
  Eigen::Isometry3d X_WC_corrected = Eigen::Isometry3d::Identity();
};

class TablePlaneStage {
 public:
  // Throws std::invalid_argument naming the field when the configuration is unusable.
  explicit TablePlaneStage(const TablePlaneConfig& config);

  const TablePlaneConfig& config() const { return config_; }

  // Run time: no allocation, no throw; deterministic (the same cloud, the same plane).
  void Calc(const PointCloud& cloud, TablePlane* out) const;

 private:
  TablePlaneConfig config_;
};

}  // namespace foresight::perception
