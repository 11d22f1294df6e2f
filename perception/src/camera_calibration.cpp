#include "foresight/perception/camera_calibration.hpp"

#include <Eigen/Eigenvalues>

#include <algorithm>
#include <cmath>
#include <vector>

namespace foresight::perception {
namespace {

// Depth of pixel (u, v) in metres; 0 when it has no measurement.
double DepthAt(const RgbdInput& frame, int u, int v) {
  if (frame.depth.type() == CV_16UC1) return frame.camera.depth_unit_m * frame.depth.at<std::uint16_t>(v, u);
  const float d = frame.depth.at<float>(v, u);
  return std::isfinite(d) && d > 0.0f ? d : 0.0;
}

Eigen::Matrix3Xd Columns(std::span<const Eigen::Vector3d> points) {
  Eigen::Matrix3Xd m(3, static_cast<Eigen::Index>(points.size()));
  for (std::size_t i = 0; i < points.size(); ++i) m.col(static_cast<Eigen::Index>(i)) = points[i];
  return m;
}

}  // namespace

Eigen::Vector3d FindMarker(const RgbdInput& frame, const std::string& name, const MarkerConfig& config) {
  if (frame.depth.empty() || (frame.depth.type() != CV_16UC1 && frame.depth.type() != CV_32FC1)) {
    throw CalibrationError(name + ": depth is empty or neither CV_16UC1 nor CV_32FC1");
  }
  // The table's distance: the median valid depth (the table fills most of the view).
  std::vector<double> depths;
  depths.reserve(frame.depth.total());
  for (int v = 0; v < frame.depth.rows; ++v) {
    for (int u = 0; u < frame.depth.cols; ++u) {
      if (const double d = DepthAt(frame, u, v); d > 0.0) depths.push_back(d);
    }
  }
  if (depths.empty()) throw CalibrationError(name + ": no valid depth pixel");
  std::nth_element(depths.begin(), depths.begin() + static_cast<std::ptrdiff_t>(depths.size() / 2), depths.end());
  const double near_m = depths[depths.size() / 2] - config.min_above_table_m;
  // The marker: every pixel well nearer than the table, back-projected and averaged.
  const models::CameraModel& c = frame.camera;
  Eigen::Vector3d sum = Eigen::Vector3d::Zero();
  int n = 0;
  for (int v = 0; v < frame.depth.rows; ++v) {
    for (int u = 0; u < frame.depth.cols; ++u) {
      const double d = DepthAt(frame, u, v);
      if (d <= 0.0 || d > near_m) continue;
      sum += Eigen::Vector3d((u - c.cx_px) / c.fx_px * d, (v - c.cy_px) / c.fy_px * d, d);
      ++n;
    }
  }
  if (n < config.min_pixels) {
    throw CalibrationError(name + ": no marker in view (" + std::to_string(n) + " pixels more than " +
                           std::to_string(config.min_above_table_m * 1e3) + " mm nearer than the table, need " +
                           std::to_string(config.min_pixels) + ")");
  }
  return sum / n;
}

CameraPoseFit FitCameraPose(std::span<const Eigen::Vector3d> p_C, std::span<const Eigen::Vector3d> p_W) {
  if (p_C.size() != p_W.size()) {
    throw CalibrationError("camera pose fit: " + std::to_string(p_C.size()) + " points seen but " +
                           std::to_string(p_W.size()) + " known");
  }
  if (p_C.size() < 3)
    throw CalibrationError("camera pose fit: needs at least 3 points, got " + std::to_string(p_C.size()));
  const Eigen::Matrix3Xd C = Columns(p_C), W = Columns(p_W);
  // Points on a line leave the rotation about it free: the spread's second axis must be real.
  const Eigen::Matrix3Xd centred = W.colwise() - W.rowwise().mean();
  const Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> spread(centred * centred.transpose());
  if (spread.eigenvalues()(1) < 1e-6 * static_cast<double>(p_W.size())) {
    throw CalibrationError("camera pose fit: the known points lie on a line (spread them over the workspace)");
  }
  CameraPoseFit fit;
  fit.X_WC.matrix() = Eigen::umeyama(C, W, false);
  const Eigen::Matrix4d scaled = Eigen::umeyama(C, W, true);
  fit.depth_scale = scaled.block<3, 1>(0, 0).norm();
  double sum_sq = 0.0;
  for (Eigen::Index i = 0; i < C.cols(); ++i) {
    const double r = (fit.X_WC * Eigen::Vector3d(C.col(i)) - W.col(i)).norm();
    sum_sq += r * r;
    fit.max_residual_m = std::max(fit.max_residual_m, r);
  }
  fit.rms_residual_m = std::sqrt(sum_sq / static_cast<double>(C.cols()));
  return fit;
}

}  // namespace foresight::perception
