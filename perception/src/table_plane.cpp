#include "foresight/perception/table_plane.hpp"

#include <Eigen/Cholesky>

#include <algorithm>
#include <cmath>
#include <optional>

#include "config_check.hpp"
#include "foresight/models/geometry.hpp"
#include "foresight/models/random.hpp"

namespace foresight::perception {
namespace {

using Vec3 = Eigen::Vector3d;

struct Plane {
  Vec3 normal = Vec3::UnitZ();  // unit, z > 0
  double offset_m = 0.0;        // normal . p = offset_m on the plane
};

// The points the stage looks at: `count` of them, spread evenly over the cloud.
struct Samples {
  const PointCloud& cloud;
  int count, stride;
  Vec3 operator[](int i) const {
    const auto k = static_cast<std::size_t>(i) * static_cast<std::size_t>(stride);
    return {cloud.x_m[k], cloud.y_m[k], cloud.z_m[k]};
  }
};

// The plane through three points, facing up; none when they are (nearly) collinear.
std::optional<Plane> Through(const Vec3& a, const Vec3& b, const Vec3& c) {
  Vec3 n = (b - a).cross(c - a);
  const double length = n.norm();
  if (length < 1e-9) return std::nullopt;
  n /= length;
  if (n.z() < 0.0) n = -n;
  return Plane{n, n.dot(a)};
}

struct Support {
  int inliers = 0, below = 0;
};

Support Count(const Plane& plane, const Samples& s, const TablePlaneConfig& config) {
  Support out;
  for (int i = 0; i < s.count; ++i) {
    const double distance_m = plane.normal.dot(s[i]) - plane.offset_m;
    out.inliers += std::abs(distance_m) <= config.inlier_band_m ? 1 : 0;
    out.below += distance_m < -config.below_m ? 1 : 0;
  }
  return out;
}

// Least squares z = a x + b y + c over the plane's inliers (the table is near level, so the
// vertical residual is the right one); the plane unchanged when they are degenerate.
Plane Refine(const Plane& plane, const Samples& s, const TablePlaneConfig& config) {
  Eigen::Matrix3d normal_matrix = Eigen::Matrix3d::Zero();
  Vec3 rhs = Vec3::Zero();
  for (int i = 0; i < s.count; ++i) {
    const Vec3 p = s[i];
    if (std::abs(plane.normal.dot(p) - plane.offset_m) > config.inlier_band_m) continue;
    const Vec3 row(p.x(), p.y(), 1.0);
    normal_matrix += row * row.transpose();
    rhs += row * p.z();
  }
  const Eigen::LDLT<Eigen::Matrix3d> solver(normal_matrix);
  if (solver.info() != Eigen::Success || std::abs(normal_matrix.determinant()) < 1e-18) return plane;
  const Vec3 abc = solver.solve(rhs);
  const Vec3 n = Vec3(-abc.x(), -abc.y(), 1.0).normalized();
  return {n, n.z() * abc.z()};
}

// The best-supported near-level plane with few points below it (RANSAC, fixed seed).
std::optional<Plane> FindTable(const Samples& s, const TablePlaneConfig& config) {
  const double min_normal_z = std::cos(config.max_tilt_deg * models::kRadPerDeg);
  const int max_below = static_cast<int>(config.max_below_fraction * s.count);
  models::RandomStream draw(0x7ab1e);
  std::optional<Plane> best;
  int best_inliers = 0;
  for (int it = 0; it < config.iterations; ++it) {
    const auto pick = [&] { return s[static_cast<int>(draw.Below(static_cast<std::uint64_t>(s.count)))]; };
    const Vec3 a = pick(), b = pick(), c = pick();
    const std::optional<Plane> plane = Through(a, b, c);
    if (!plane || plane->normal.z() < min_normal_z) continue;
    const Support support = Count(*plane, s, config);
    if (support.below > max_below || support.inliers <= best_inliers) continue;
    best = plane, best_inliers = support.inliers;
  }
  if (!best || best_inliers < config.min_inlier_fraction * s.count) return std::nullopt;
  Plane table = *best;
  for (int pass = 0; pass < 3; ++pass) table = Refine(table, s, config);
  return table;
}

}  // namespace

TablePlaneStage::TablePlaneStage(const TablePlaneConfig& config) : config_(config) {
  using internal::RequireConfig;
  RequireConfig(config.max_samples >= 3, "table_plane.max_samples", config.max_samples, ">= 3");
  RequireConfig(config.iterations >= 1, "table_plane.iterations", config.iterations, ">= 1");
  RequireConfig(config.inlier_band_m > 0.0, "table_plane.inlier_band_m", config.inlier_band_m, "> 0");
  RequireConfig(config.below_m > 0.0, "table_plane.below_m", config.below_m, "> 0");
  RequireConfig(config.max_below_fraction >= 0.0 && config.max_below_fraction <= 1.0, "table_plane.max_below_fraction",
                config.max_below_fraction, "0 .. 1");
  RequireConfig(config.min_inlier_fraction >= 0.0 && config.min_inlier_fraction <= 1.0,
                "table_plane.min_inlier_fraction", config.min_inlier_fraction, "0 .. 1");
  RequireConfig(config.max_tilt_deg > 0.0 && config.max_tilt_deg < 90.0, "table_plane.max_tilt_deg",
                config.max_tilt_deg, "in (0, 90)");
  RequireConfig(config.max_height_m > 0.0, "table_plane.max_height_m", config.max_height_m, "> 0");
  RequireConfig(config.warn_tilt_deg >= 0.0, "table_plane.warn_tilt_deg", config.warn_tilt_deg, ">= 0");
  RequireConfig(config.warn_height_m >= 0.0, "table_plane.warn_height_m", config.warn_height_m, ">= 0");
}

void TablePlaneStage::Calc(const PointCloud& cloud, TablePlane* out) const {
  *out = TablePlane{};
  if (!config_.enabled || cloud.size < 3) return;
  const int count = std::min(cloud.size, config_.max_samples);
  const Samples samples{cloud, count, cloud.size / count};
  out->samples = count;
  const std::optional<Plane> table = FindTable(samples, config_);
  if (!table) return;
  out->normal_W = table->normal;
  out->inliers = Count(*table, samples, config_).inliers;
  // The point of the table on the camera's optical axis: the pivot of the correction.
  const Vec3 origin_W = cloud.X_WC.translation(), axis_W = cloud.X_WC.linear().col(2);
  const double along = table->normal.dot(axis_W);
  const double t_m = std::abs(along) > 1e-6 ? (table->offset_m - table->normal.dot(origin_W)) / along : 0.0;
  out->point_W = origin_W + t_m * axis_W;
  out->tilt_deg = std::acos(std::clamp(table->normal.z(), -1.0, 1.0)) / models::kRadPerDeg;
  out->table_height_m = out->point_W.z();
  if (std::abs(out->table_height_m) > config_.max_height_m) {
    *out = TablePlane{};  // a level layer of tops with next to no table in view
    out->samples = count;
    return;
  }
  out->found = true;
  out->beyond_warning = out->tilt_deg > config_.warn_tilt_deg || std::abs(out->table_height_m) > config_.warn_height_m;
  // Turn the camera about its own centre until the table is level (a camera tilted on its mount),
  // then move it vertically until the table is z = 0; its x, y and yaw stay.
  const Eigen::Matrix3d level = Eigen::Quaterniond::FromTwoVectors(table->normal, Vec3::UnitZ()).toRotationMatrix();
  const double levelled_table_z_m = (level * (out->point_W - origin_W) + origin_W).z();
  out->X_WC_corrected.linear() = level * cloud.X_WC.linear();
  out->X_WC_corrected.translation() = origin_W - Vec3(0.0, 0.0, levelled_table_z_m);
}

}  // namespace foresight::perception
