#include "foresight/perception/point_cloud.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <limits>

#include "config_check.hpp"

namespace foresight::perception {
namespace {

// Image rectangle [u0, u1) x [v0, v1) that can see the box workspace x [z_min, z_max]: the
// bounding box of its 8 projected corners; empty when the whole box is behind the camera, the
// whole image when only part of it is.
struct Roi {
  int u0, u1, v0, v1;
};
Roi ViewOfVolume(const models::CameraModel& cam, const models::Workspace& ws, double z_min, double z_max) {
  const Eigen::Isometry3d X_CW = cam.X_WC.inverse();
  double u_lo = 1e30, u_hi = -1e30, v_lo = 1e30, v_hi = -1e30;
  int behind = 0;
  for (int i = 0; i < 8; ++i) {
    const Eigen::Vector3d p_W((i & 1) ? ws.x_max_m : ws.x_min_m, (i & 2) ? ws.y_max_m : ws.y_min_m,
                              (i & 4) ? z_max : z_min);
    const Eigen::Vector3d p_C = X_CW * p_W;
    if (p_C.z() <= 1e-3) {
      ++behind;
      continue;
    }
    const double u = cam.fx_px * p_C.x() / p_C.z() + cam.cx_px;
    const double v = cam.fy_px * p_C.y() / p_C.z() + cam.cy_px;
    u_lo = std::min(u_lo, u), u_hi = std::max(u_hi, u), v_lo = std::min(v_lo, v), v_hi = std::max(v_hi, v);
  }
  if (behind == 8) return {0, 0, 0, 0};
  if (behind > 0) return {0, cam.width_px, 0, cam.height_px};
  auto clamp = [](double x, int hi) { return static_cast<int>(std::clamp(x, 0.0, static_cast<double>(hi))); };
  return {clamp(std::floor(u_lo) - 1, cam.width_px), clamp(std::ceil(u_hi) + 2, cam.width_px),
          clamp(std::floor(v_lo) - 1, cam.height_px), clamp(std::ceil(v_hi) + 2, cam.height_px)};
}

// Deprojects the rows [v0, v1) x columns [u0, u1) of a depth image of element type T (Z16
// counts scaled by `unit`, or metres with unit 1); returns the number of points written.
template <typename T>
int Scan(const cv::Mat& depth, const models::CameraModel& cam, const Roi& roi, float unit, const float box[6],
         PointCloud* out, int* invalid) {
  // p_W = t + z * (a_u * c0 + b_v * c1 + c2) with a_u = (u - cx) / fx, b_v = (v - cy) / fy and
  // c0, c1, c2 the columns of R_WC: per row, only the z scaling and one add per axis remain.
  const Eigen::Matrix3d R = cam.X_WC.linear();
  const Eigen::Vector3d t = cam.X_WC.translation();
  const Eigen::Vector3d du = R.col(0) / cam.fx_px;  // ray change per pixel along u
  const auto dx = static_cast<float>(du.x()), dy = static_cast<float>(du.y()), dz = static_cast<float>(du.z());
  const auto tx = static_cast<float>(t.x()), ty = static_cast<float>(t.y()), tz = static_cast<float>(t.z());
  constexpr float kInf = std::numeric_limits<float>::infinity();
  float* xs = out->x_m.data();
  float* ys = out->y_m.data();
  float* zs = out->z_m.data();
  std::int32_t* px = out->pixel.data();
  int n = 0, bad = 0;
  // Chunks of a row: the arithmetic first (branch-free, vectorisable), then a branch-free
  // compaction (every slot is written, the count advances only for kept points; n never
  // passes the pixels seen, so the writes stay inside the buffers).
  constexpr int kChunk = 64;
  std::array<float, kChunk> xc{}, yc{}, hc{};
  std::array<int, kChunk> keep{};
  for (int v = roi.v0; v < roi.v1; ++v) {
    const Eigen::Vector3d row = ((v - cam.cy_px) / cam.fy_px) * R.col(1) + R.col(2) + (roi.u0 - cam.cx_px) * du;
    const auto rx = static_cast<float>(row.x()), ry = static_cast<float>(row.y()), rz = static_cast<float>(row.z());
    const T* d = depth.ptr<T>(v);
    for (int u0 = roi.u0; u0 < roi.u1; u0 += kChunk) {
      const int m = std::min(kChunk, roi.u1 - u0);
      const auto a0 = static_cast<float>(u0 - roi.u0);
      for (int j = 0; j < m; ++j) {
        const auto k = static_cast<std::size_t>(j);
        const float z = static_cast<float>(d[u0 + j]) * unit;
        const float a = a0 + static_cast<float>(j);
        xc[k] = tx + z * (rx + a * dx);
        yc[k] = ty + z * (ry + a * dy);
        hc[k] = tz + z * (rz + a * dz);
        const int measured = static_cast<int>(z > 0.0f) & static_cast<int>(z < kInf);  // NaN fails both
        keep[k] = measured & static_cast<int>(xc[k] >= box[0]) & static_cast<int>(xc[k] <= box[1]) &
                  static_cast<int>(yc[k] >= box[2]) & static_cast<int>(yc[k] <= box[3]) &
                  static_cast<int>(hc[k] >= box[4]) & static_cast<int>(hc[k] <= box[5]);
        bad += 1 - measured;
      }
      for (int j = 0; j < m; ++j) {
        const auto k = static_cast<std::size_t>(j);
        xs[n] = xc[k], ys[n] = yc[k], zs[n] = hc[k];
        px[n] = v * cam.width_px + u0 + j;
        n += keep[k];
      }
    }
  }
  *invalid = bad;
  return n;
}

}  // namespace

PointCloudStage::PointCloudStage(const models::Workspace& workspace, int width_px, int height_px,
                                 const PointCloudConfig& config)
    : workspace_(workspace), width_px_(width_px), height_px_(height_px), config_(config) {
  internal::RequireConfig(width_px >= 1 && width_px <= 8192, "camera.width_px", width_px, "1 .. 8192");
  internal::RequireConfig(height_px >= 1 && height_px <= 8192, "camera.height_px", height_px, "1 .. 8192");
  internal::RequireConfig(workspace.x_max_m > workspace.x_min_m, "grid.workspace.x_max_m", workspace.x_max_m,
                          "above x_min_m");
  internal::RequireConfig(workspace.y_max_m > workspace.y_min_m, "grid.workspace.y_max_m", workspace.y_max_m,
                          "above y_min_m");
  internal::RequireConfig(std::isfinite(config.z_min_m), "point_cloud.z_min_m", config.z_min_m, "a finite value");
  internal::RequireConfig(config.z_max_m > config.z_min_m && std::isfinite(config.z_max_m), "point_cloud.z_max_m",
                          config.z_max_m, "a finite value above z_min_m");
}

PointCloud PointCloudStage::AllocateOutput() const {
  PointCloud c;
  const auto n = static_cast<std::size_t>(width_px_) * static_cast<std::size_t>(height_px_);
  c.x_m.resize(n);
  c.y_m.resize(n);
  c.z_m.resize(n);
  c.pixel.resize(n);
  return c;
}

void PointCloudStage::Calc(const RgbdInput& input, PointCloud* out) const {
  const models::CameraModel& cam = input.camera;
  const Roi roi = ViewOfVolume(cam, workspace_, config_.z_min_m, config_.z_max_m);
  const float box[6] = {static_cast<float>(workspace_.x_min_m), static_cast<float>(workspace_.x_max_m),
                        static_cast<float>(workspace_.y_min_m), static_cast<float>(workspace_.y_max_m),
                        static_cast<float>(config_.z_min_m),    static_cast<float>(config_.z_max_m)};
  int invalid = 0;
  out->size = input.depth.type() == CV_16UC1
                  ? Scan<std::uint16_t>(input.depth, cam, roi, static_cast<float>(cam.depth_unit_m), box, out, &invalid)
                  : Scan<float>(input.depth, cam, roi, 1.0f, box, out, &invalid);
  out->X_WC = cam.X_WC;
  out->roi_pixels = (roi.u1 - roi.u0) * (roi.v1 - roi.v0);
  out->invalid_pixels = invalid;
}

}  // namespace foresight::perception
