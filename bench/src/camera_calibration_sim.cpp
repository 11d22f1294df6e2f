#include "foresight/bench/camera_calibration_sim.hpp"

#include "foresight/models/geometry.hpp"
#include "foresight/models/random.hpp"
#include "foresight/models/workspace.hpp"
#include "foresight/sim_hil/rgbd_camera.hpp"

#include <cmath>
#include <string>
#include <vector>

namespace foresight::bench {
namespace {

constexpr double kPlateSide_m = 0.04, kPlateThickness_m = 0.002;

// The plate with its top face's centre at top_W (level, as the gripper holds it).
sim_hil::RenderBody Plate(const Eigen::Vector3d& top_W) {
  Eigen::Isometry3d X_WB = Eigen::Isometry3d::Identity();
  X_WB.translation() = top_W - Eigen::Vector3d(0.0, 0.0, 0.5 * kPlateThickness_m);
  return sim_hil::BoxBody(Eigen::Vector3d(0.5 * kPlateSide_m, 0.5 * kPlateSide_m, 0.5 * kPlateThickness_m), X_WB,
                          Eigen::Vector3d(0.9, 0.9, 0.9));
}

double RotationAngleDeg(const Eigen::Matrix3d& a, const Eigen::Matrix3d& b) {
  return Eigen::AngleAxisd(a.transpose() * b).angle() / models::kRadPerDeg;
}

Eigen::Vector3d RandomUnit(models::RandomStream* rng) {
  return Eigen::Vector3d(rng->Normal(), rng->Normal(), rng->Normal()).normalized();
}

}  // namespace

SimCalibrationResult RunSimulatedCameraCalibration(const SimCalibrationOptions& options) {
  SimCalibrationResult r;
  r.configured = sim_hil::CameraConfig{}.model;
  // The true camera: displaced by offset_mm and turned by tilt_deg about its centre.
  models::RandomStream rng(models::HashKeys(options.seed, 0xca11b));
  r.truth = r.configured;
  r.truth.X_WC.translation() += 1e-3 * options.offset_mm * RandomUnit(&rng);
  r.truth.X_WC.linear() =
      Eigen::AngleAxisd(options.tilt_deg * models::kRadPerDeg, RandomUnit(&rng)) * r.truth.X_WC.linear();
  sim_hil::CameraConfig camera;
  camera.model = r.truth;
  camera.noise.enabled = options.noise;
  // The marker at each known point; its position in C from the frame alone.
  const models::Workspace ws;
  std::vector<Eigen::Vector3d> p_C, p_W;
  for (int i = 0; i < 9; ++i) {
    const int column = i % 3, row = i / 3;
    const double x = ws.x_min_m + (0.2 + 0.3 * column) * (ws.x_max_m - ws.x_min_m);
    const double y = ws.y_min_m + (0.2 + 0.3 * row) * (ws.y_max_m - ws.y_min_m);
    const Eigen::Vector3d top_W(x, y, i % 2 == 0 ? 0.08 : 0.14);
    camera.noise.seed = models::HashKeys(options.seed, static_cast<std::uint64_t>(i));
    const std::vector<sim_hil::RenderBody> marker = {Plate(top_W)};
    const sim_hil::RgbdFrame frame = sim_hil::SceneRenderer(camera).RenderRgbd(marker);
    const perception::RgbdInput input{frame.depth, frame.rgb, r.configured};
    p_C.push_back(perception::FindMarker(input, "marker frame " + std::to_string(i)));
    p_W.push_back(top_W);
    r.depth_frames.push_back(frame.depth);
  }
  r.marker_top_W = p_W;
  r.points = static_cast<int>(p_W.size());
  r.fit = perception::FitCameraPose(p_C, p_W);
  r.estimated = r.configured;
  r.estimated.X_WC = r.fit.X_WC;
  r.position_error_mm = 1e3 * (r.estimated.X_WC.translation() - r.truth.X_WC.translation()).norm();
  r.rotation_error_deg = RotationAngleDeg(r.estimated.X_WC.linear(), r.truth.X_WC.linear());
  r.configured_position_error_mm = 1e3 * (r.configured.X_WC.translation() - r.truth.X_WC.translation()).norm();
  r.configured_rotation_error_deg = RotationAngleDeg(r.configured.X_WC.linear(), r.truth.X_WC.linear());
  return r;
}

}  // namespace foresight::bench
