#include "foresight/perception/instance_fit.hpp"

#include <Eigen/Dense>
#include <algorithm>
#include <cmath>
#include <limits>

#include "config_check.hpp"

namespace foresight::perception {
namespace {

using models::Cross;
using models::Vec2;

constexpr double kFieldResolution_m = 0.001;
constexpr int kCoarseIterations = 4;  // Gauss-Newton iterations every start gets
constexpr double kFieldMargin_m = 0.012;

double SegmentDistance(const Vec2& p, const Vec2& a, const Vec2& b) {
  const Vec2 ab = b - a;
  const double t = std::clamp((p - a).dot(ab) / std::max(ab.squaredNorm(), 1e-18), 0.0, 1.0);
  return (p - (a + t * ab)).norm();
}

// Centroid and principal axis of a point set given by its sums (area moments).
struct Moments {
  double n = 0.0, sx = 0.0, sy = 0.0, sxx = 0.0, syy = 0.0, sxy = 0.0;
  void Add(double x, double y) { n += 1, sx += x, sy += y, sxx += x * x, syy += y * y, sxy += x * y; }
  Vec2 Centroid() const { return {sx / n, sy / n}; }
  // Angle of the major axis and the ratio of the larger to the smaller second moment.
  double Angle(double* ratio) const {
    const Vec2 c = Centroid();
    const double a = sxx / n - c.x() * c.x(), b = syy / n - c.y() * c.y(), d = sxy / n - c.x() * c.y();
    const double mean = 0.5 * (a + b), dev = std::sqrt(0.25 * (a - b) * (a - b) + d * d);
    if (ratio != nullptr) *ratio = (mean + dev) / std::max(mean - dev, 1e-18);
    return 0.5 * std::atan2(2.0 * d, a - b);
  }
};

// Convex hull (counter-clockwise, Andrew's monotone chain) of points sorted by x then y, written
// over `hull` (capacity 2 * n); returns the vertex count.
int MonotoneHull(std::span<const Vec2> sorted, Vec2* hull) {
  const int n = static_cast<int>(sorted.size());
  if (n < 3) {
    std::copy(sorted.begin(), sorted.end(), hull);
    return n;
  }
  int k = 0;
  for (int i = 0; i < n; ++i) {
    while (k >= 2 && Cross(hull[k - 1] - hull[k - 2], sorted[static_cast<std::size_t>(i)] - hull[k - 2]) <= 1e-15) --k;
    hull[k++] = sorted[static_cast<std::size_t>(i)];
  }
  for (int i = n - 2, lower = k + 1; i >= 0; --i) {
    while (k >= lower && Cross(hull[k - 1] - hull[k - 2], sorted[static_cast<std::size_t>(i)] - hull[k - 2]) <= 1e-15)
      --k;
    hull[k++] = sorted[static_cast<std::size_t>(i)];
  }
  return k - 1;
}

// Drops the vertex spanning the smallest triangle until the polygon fits ConvexPolygon, then
// moves every edge outward by `offset_m`.
models::ConvexPolygon ReduceAndOffset(Vec2* v, int n, double offset_m) {
  while (n > models::kMaxPolygonVertices) {
    int best = 0;
    double best_area = std::numeric_limits<double>::max();
    for (int i = 0; i < n; ++i) {
      const double a = std::abs(Cross(v[(i + 1) % n] - v[i], v[(i + n - 1) % n] - v[i]));
      if (a < best_area) best_area = a, best = i;
    }
    std::copy(v + best + 1, v + n, v + best);
    --n;
  }
  std::array<Vec2, models::kMaxPolygonVertices> out{};
  for (int i = 0; i < n; ++i) {
    const Vec2 e0 = v[i] - v[(i + n - 1) % n], e1 = v[(i + 1) % n] - v[i];
    const Vec2 n0 = Vec2(e0.y(), -e0.x()).normalized(), n1 = Vec2(e1.y(), -e1.x()).normalized();
    out[static_cast<std::size_t>(i)] = v[i] + offset_m * (n0 + n1) / std::max(1.0 + n0.dot(n1), 0.2);
  }
  return models::ConvexPolygon::FromVertices({out.data(), static_cast<std::size_t>(n)});
}

}  // namespace

InstanceFitStage::InstanceFitStage(const models::HeightmapGrid& grid, const InstanceFitConfig& config)
    : grid_(grid), config_(config) {
  const auto require = internal::RequireConfig;
  require(config.match_min_iou > 0.0 && config.match_min_iou <= 1.0, "fit.match_min_iou", config.match_min_iou,
          "in (0, 1]");
  require(config.match_max_rms_m > 0.0, "fit.match_max_rms_m", config.match_max_rms_m, "> 0");
  require(config.height_tolerance_m > 0.0, "fit.height_tolerance_m", config.height_tolerance_m, "> 0");
  require(config.min_area_ratio > 0.0 && config.min_area_ratio < 1.0, "fit.min_area_ratio", config.min_area_ratio,
          "in (0, 1)");
  require(config.max_area_ratio > 1.0, "fit.max_area_ratio", config.max_area_ratio, "> 1");
  require(std::abs(config.hull_outset_m) < grid.resolution_m, "fit.hull_outset_m", config.hull_outset_m,
          "smaller than the grid resolution");
  require(std::abs(config.boundary_inset_m) < grid.resolution_m, "fit.boundary_inset_m", config.boundary_inset_m,
          "smaller than the grid resolution");
  require(config.max_fit_points >= 8, "fit.max_fit_points", config.max_fit_points, ">= 8");
  require(config.fit_iterations >= kCoarseIterations, "fit.fit_iterations", config.fit_iterations, ">= 4");
  require(config.huber_m > 0.0, "fit.huber_m", config.huber_m, "> 0");
  require(config.min_solidity > 0.0 && config.min_solidity <= 1.0, "fit.min_solidity", config.min_solidity,
          "in (0, 1]");

  // One signed-distance field per library shape, over its outline (edges shared by two convex
  // parts are inside the union and left out).
  for (const models::ShapeDef& def : models::BuiltinShapes()) {
    Template t;
    t.shape_class = def.shape_class;
    t.symmetry_order = def.symmetry_order;
    t.area_m2 = def.cross_section_B.Area();
    t.height_m = def.height_m;
    t.origin_m = def.cross_section_B.BoundingRadius() + kFieldMargin_m;
    t.size = static_cast<int>(std::ceil(2.0 * t.origin_m / kFieldResolution_m)) + 1;
    std::vector<std::pair<Vec2, Vec2>> outline;
    constexpr int kPiecesPerEdge = 16;
    for (const models::ConvexPolygon& part : def.cross_section_B.parts()) {
      for (int i = 0; i < part.size(); ++i) {
        const Vec2 &a = part[i], &b = part[(i + 1) % part.size()];
        if ((b - a).norm() < 1e-9) continue;
        const Vec2 normal = Vec2(b.y() - a.y(), a.x() - b.x()).normalized();
        for (int k = 0; k < kPiecesPerEdge; ++k) {
          const Vec2 p = a + (b - a) * (k / static_cast<double>(kPiecesPerEdge));
          const Vec2 q = a + (b - a) * ((k + 1) / static_cast<double>(kPiecesPerEdge));
          if (!def.cross_section_B.Contains(0.5 * (p + q) + 1e-6 * normal)) outline.emplace_back(p, q);
        }
      }
    }
    t.distance_m.resize(static_cast<std::size_t>(t.size) * static_cast<std::size_t>(t.size));
    Moments m;
    for (int iy = 0; iy < t.size; ++iy) {
      for (int ix = 0; ix < t.size; ++ix) {
        const Vec2 p(ix * kFieldResolution_m - t.origin_m, iy * kFieldResolution_m - t.origin_m);
        double dist = std::numeric_limits<double>::max();
        for (const auto& [a, b] : outline) dist = std::min(dist, SegmentDistance(p, a, b));
        const bool inside = def.cross_section_B.Contains(p);
        if (inside) m.Add(p.x(), p.y());
        t.distance_m[static_cast<std::size_t>(iy) * static_cast<std::size_t>(t.size) + static_cast<std::size_t>(ix)] =
            static_cast<float>(inside ? -dist : dist);
      }
    }
    double ratio = 1.0;
    t.centroid_B = m.Centroid();
    t.principal_angle_B = m.Angle(&ratio);
    t.anisotropic = ratio > 1.3;
    templates_.push_back(std::move(t));
  }
}

InstanceFitStage::Scratch InstanceFitStage::AllocateScratch() const {
  const auto cells = static_cast<std::size_t>(grid_.rows) * static_cast<std::size_t>(grid_.cols);
  Scratch s;
  s.stamp.assign(cells, 0);
  s.boundary.resize(cells);
  s.heights.resize(cells);
  s.work.resize(cells);
  s.points.resize(4 * static_cast<std::size_t>(grid_.rows + grid_.cols) + 16);
  return s;
}

double InstanceFitStage::Lookup(const Template& t, double qx, double qy, double* gx, double* gy) const {
  // Bilinear inside the field; outside, the border value plus the distance to the border.
  const double fx = (qx + t.origin_m) / kFieldResolution_m, fy = (qy + t.origin_m) / kFieldResolution_m;
  const double hi = t.size - 1.001;
  const double cx = std::clamp(fx, 0.0, hi), cy = std::clamp(fy, 0.0, hi);
  const int ix = static_cast<int>(cx), iy = static_cast<int>(cy);
  const double a = cx - ix, b = cy - iy;
  const float* row0 = t.distance_m.data() + static_cast<std::size_t>(iy) * static_cast<std::size_t>(t.size) + ix;
  const float* row1 = row0 + t.size;
  const double v00 = row0[0], v10 = row0[1], v01 = row1[0], v11 = row1[1];
  double value = (1 - b) * ((1 - a) * v00 + a * v10) + b * ((1 - a) * v01 + a * v11);
  double grad_x = ((1 - b) * (v10 - v00) + b * (v11 - v01)) / kFieldResolution_m;
  double grad_y = ((1 - a) * (v01 - v00) + a * (v11 - v10)) / kFieldResolution_m;
  const double ox = (fx - cx) * kFieldResolution_m, oy = (fy - cy) * kFieldResolution_m;
  if (ox != 0.0 || oy != 0.0) {
    const double out = std::hypot(ox, oy);
    value += out;
    grad_x = ox / out, grad_y = oy / out;
  }
  if (gx != nullptr) *gx = grad_x, *gy = grad_y;
  return value;
}

double InstanceFitStage::ShapeDistance(models::ShapeClass shape_class, const Vec2& p_B) const {
  return Lookup(templates_[static_cast<std::size_t>(shape_class)], p_B.x(), p_B.y(), nullptr, nullptr);
}

InstanceFitStage::Fit InstanceFitStage::FitTemplate(const Template& t, const models::Pose2& start,
                                                    std::span<const Vec2> points, int iterations) const {
  // Gauss-Newton on r_i = d(R^T (p_i - x)) + inset over (x, y, yaw), Huber-weighted; the yaw is
  // held for a continuous symmetry.
  Fit fit{start, 0.0, 0.0};
  const bool free_yaw = t.symmetry_order != 0;
  const double inset = config_.boundary_inset_m;
  for (int iter = 0; iter < iterations; ++iter) {
    Eigen::Matrix3d H = Eigen::Matrix3d::Zero();
    Eigen::Vector3d g = Eigen::Vector3d::Zero();
    const double c = std::cos(fit.pose.yaw_rad), s = std::sin(fit.pose.yaw_rad);
    double r2 = 0.0;
    for (const Vec2& p : points) {
      const double dx = p.x() - fit.pose.x_m, dy = p.y() - fit.pose.y_m;
      const double qx = c * dx + s * dy, qy = -s * dx + c * dy;
      double gx = 0.0, gy = 0.0;
      const double r = Lookup(t, qx, qy, &gx, &gy) + inset;
      const double w = std::abs(r) <= config_.huber_m ? 1.0 : config_.huber_m / std::abs(r);
      const Eigen::Vector3d J(-(c * gx - s * gy), -(s * gx + c * gy), free_yaw ? gx * qy - gy * qx : 0.0);
      H.noalias() += w * J * J.transpose();
      g.noalias() += w * r * J;
      r2 += r * r;
    }
    // Unweighted: the residual a wrong shape leaves must count in full.
    fit.rms_m = std::sqrt(r2 / static_cast<double>(std::max<std::size_t>(points.size(), 1)));
    H.diagonal() += Eigen::Vector3d(1e-6, 1e-6, free_yaw ? 1e-9 : 1.0) + 1e-3 * H.diagonal();
    const Eigen::Vector3d step = -H.ldlt().solve(g);
    if (!step.allFinite()) break;
    fit.pose.x_m += step.x();
    fit.pose.y_m += step.y();
    fit.pose.yaw_rad = models::WrapAngle(fit.pose.yaw_rad + std::clamp(step.z(), -0.3, 0.3));
    if (std::abs(step.x()) + std::abs(step.y()) < 2e-6 && std::abs(step.z()) < 2e-5) break;
  }
  return fit;
}

double InstanceFitStage::Iou(const Template& t, const models::Pose2& pose, std::span<const std::int32_t> cells) const {
  // A cell is inside the shape when its centre is.
  const double c = std::cos(pose.yaw_rad), s = std::sin(pose.yaw_rad);
  int inside = 0;
  for (std::int32_t k : cells) {
    const Vec2 p = grid_.CellToWorld(k / grid_.cols, k % grid_.cols);
    const double dx = p.x() - pose.x_m, dy = p.y() - pose.y_m;
    if (Lookup(t, c * dx + s * dy, -s * dx + c * dy, nullptr, nullptr) <= 0.0) ++inside;
  }
  const double cell_area = grid_.resolution_m * grid_.resolution_m;
  const double inter = inside * cell_area;
  return std::min(1.0, inter / (t.area_m2 + static_cast<double>(cells.size()) * cell_area - inter));
}

void InstanceFitStage::Calc(std::span<const std::int32_t> cells, std::size_t visible, const Heightmap& hm,
                            Scratch* scratch, InstanceEstimate* out) const {
  const int rows = grid_.rows, cols = grid_.cols;
  const double cell_area = grid_.resolution_m * grid_.resolution_m;
  const float* top = hm.height_m.ptr<float>();
  const std::uint8_t* rgb = hm.rgb.ptr<std::uint8_t>();
  *out = InstanceEstimate{};
  out->cells = static_cast<int>(cells.size());
  out->area_m2 = static_cast<double>(cells.size()) * cell_area;
  visible = std::min(visible, cells.size());
  if (visible == 0) return;

  // Membership marks and moments of all cells; colour and heights of the visible ones.
  const std::uint32_t mark = ++scratch->current;
  if (mark == 0) std::fill(scratch->stamp.begin(), scratch->stamp.end(), 0u);
  Moments m;
  double sum_rgb[3] = {0.0, 0.0, 0.0};
  for (std::size_t i = 0; i < cells.size(); ++i) {
    const std::int32_t k = cells[i];
    scratch->stamp[static_cast<std::size_t>(k)] = mark;
    const Vec2 p = grid_.CellToWorld(k / cols, k % cols);
    m.Add(p.x(), p.y());
    if (i >= visible) continue;
    scratch->heights[i] = top[k];
    for (int ch = 0; ch < 3; ++ch) sum_rgb[ch] += rgb[3 * k + ch];
  }
  for (int ch = 0; ch < 3; ++ch)
    out->mean_rgb[static_cast<std::size_t>(ch)] = static_cast<float>(sum_rgb[ch] / static_cast<double>(visible));
  const auto mid = scratch->heights.begin() + static_cast<std::ptrdiff_t>(visible / 2);
  std::nth_element(scratch->heights.begin(), mid, scratch->heights.begin() + static_cast<std::ptrdiff_t>(visible));
  out->height_m = *mid;

  // Boundary cells (a 4-neighbour outside the instance); grid-border and unobserved neighbours
  // mark truncation.
  int num_boundary = 0, unobserved = 0;
  bool at_border = false;
  for (std::int32_t k : cells) {
    const int r = k / cols, c = k % cols;
    bool boundary = false, next_to_unobserved = false;
    const int nbr[4][2] = {{r - 1, c}, {r + 1, c}, {r, c - 1}, {r, c + 1}};
    for (const auto& [rr, cc] : nbr) {
      if (rr < 0 || cc < 0 || rr >= rows || cc >= cols) {
        at_border = true;
        continue;
      }
      const int q = rr * cols + cc;
      if (scratch->stamp[static_cast<std::size_t>(q)] != mark) {
        boundary = true;
        // Missing data: unobserved for 3 cells outward (not a hole at an edge) on the side
        // facing the viewpoint (the far side is the object's own shadow).
        const int r3 = r + 3 * (rr - r), c3 = c + 3 * (cc - c);
        const bool deep = r3 < 0 || c3 < 0 || r3 >= rows || c3 >= cols || std::isnan(top[r3 * cols + c3]);
        const Vec2 to_view = hm.p_WC.head<2>() - grid_.CellToWorld(rr, cc);
        const bool facing_view = to_view.dot(Vec2(rr - r, cc - c)) > 0.0;
        if (std::isnan(top[q]) && deep && facing_view) next_to_unobserved = true;
      }
    }
    if (boundary) {
      scratch->boundary[static_cast<std::size_t>(num_boundary++)] = k;
      unobserved += next_to_unobserved ? 1 : 0;
    }
  }
  out->truncated = at_border || unobserved > 0.25 * num_boundary;

  // Fit points: the boundary cells, evenly subsampled.
  const int stride = std::max(1, (num_boundary + config_.max_fit_points - 1) / config_.max_fit_points);
  int num_points = 0;
  for (int i = 0; i < num_boundary; i += stride) {
    const std::int32_t k = scratch->boundary[static_cast<std::size_t>(i)];
    scratch->points[static_cast<std::size_t>(num_points++)] = grid_.CellToWorld(k / cols, k % cols);
  }
  const std::span<const Vec2> points(scratch->points.data(), static_cast<std::size_t>(num_points));

  // Starts: centroid and principal axis of the cells; a 4-fold moment for square-like shapes.
  const Vec2 centroid = m.Centroid();
  out->centroid_W = centroid;
  double ratio = 1.0;
  const double axis = m.Angle(&ratio);
  double s4 = 0.0, c4 = 0.0;
  for (const Vec2& p : points) {
    const Vec2 d = p - centroid;
    const double w = d.squaredNorm() * d.squaredNorm(), phi = std::atan2(d.y(), d.x());
    s4 += w * std::sin(4 * phi), c4 += w * std::cos(4 * phi);
  }
  const double square_yaw = 0.25 * (std::atan2(s4, c4) - models::kPi);  // corners at yaw + 45 deg

  // Every plausible shape from each of its starts (the best start by boundary residual); then
  // the IoU of the shapes whose residual is within twice (or 1 mm of) the best.
  struct Candidate {
    const Template* t;
    Fit fit;
  };
  std::array<Candidate, 2 * models::kNumBuiltinShapes> candidates{};
  int num_candidates = 0;
  double best_rms = std::numeric_limits<double>::max();
  for (const Template& t : templates_) {
    const double area_ratio = out->area_m2 / t.area_m2;
    if (area_ratio < config_.min_area_ratio || area_ratio > config_.max_area_ratio) continue;
    if (std::abs(out->height_m - t.height_m) > config_.height_tolerance_m) continue;
    std::array<double, 2> yaws{};
    int num_starts = 1;
    if (t.symmetry_order == 0) {
      yaws[0] = 0.0;
    } else if (t.anisotropic) {
      yaws[0] = axis - t.principal_angle_B;
      yaws[1] = yaws[0] + models::kPi;
      num_starts = t.symmetry_order == 1 ? 2 : 1;
    } else {
      yaws[0] = square_yaw;
      yaws[1] = square_yaw + 0.25 * models::kPi;
      num_starts = 2;
    }
    for (int i = 0; i < num_starts; ++i) {
      const double yaw = yaws[static_cast<std::size_t>(i)];
      const Vec2 origin = centroid - models::Pose2{0.0, 0.0, yaw}.Rotate(t.centroid_B);
      const Fit f = FitTemplate(t, {origin.x(), origin.y(), yaw}, points, kCoarseIterations);
      candidates[static_cast<std::size_t>(num_candidates++)] = {&t, f};
      best_rms = std::min(best_rms, f.rms_m);
    }
  }
  // Coarse to fine: the starts still competitive after the first iterations run to convergence.
  auto competitive = [&](const Fit& f) { return f.rms_m <= std::max(2.0 * best_rms, best_rms + 0.001); };
  const double coarse_best = best_rms;
  for (int i = 0; i < num_candidates; ++i) {
    Candidate& cand = candidates[static_cast<std::size_t>(i)];
    if (cand.fit.rms_m > std::max(2.0 * coarse_best, coarse_best + 0.001)) continue;
    cand.fit = FitTemplate(*cand.t, cand.fit.pose, points, config_.fit_iterations - kCoarseIterations);
    best_rms = std::min(best_rms, cand.fit.rms_m);
  }
  Fit best{}, runner_up{};
  models::ShapeClass best_class = models::ShapeClass::kUnknown, runner_class = models::ShapeClass::kUnknown;
  // Each shape keeps its best start (a shape's starts are neighbours in the list); the
  // competitive shapes are scored by IoU.
  for (int i = 1; i < num_candidates; ++i) {
    Candidate& a = candidates[static_cast<std::size_t>(i) - 1];
    Candidate& b = candidates[static_cast<std::size_t>(i)];
    if (a.t == b.t) (a.fit.rms_m <= b.fit.rms_m ? b : a).fit.rms_m = std::numeric_limits<double>::infinity();
  }
  // A match needs both the IoU and the residual; the best match (else the best IoU, for the
  // record) and the runner-up are kept.
  auto matches = [&](const Fit& f) { return f.iou >= config_.match_min_iou && f.rms_m <= config_.match_max_rms_m; };
  for (int i = 0; i < num_candidates; ++i) {
    Candidate& cand = candidates[static_cast<std::size_t>(i)];
    if (!competitive(cand.fit)) continue;
    cand.fit.iou = Iou(*cand.t, cand.fit.pose, cells);
    const bool better = matches(cand.fit) != matches(best) ? matches(cand.fit) : cand.fit.iou > best.iou;
    if (best_class == models::ShapeClass::kUnknown || better) {
      runner_up = best, runner_class = best_class;
      best = cand.fit, best_class = cand.t->shape_class;
    } else if (cand.fit.iou > runner_up.iou) {
      runner_up = cand.fit, runner_class = cand.t->shape_class;
    }
  }
  out->match_iou = best.iou;
  out->runner_up_class = runner_class;
  out->runner_up_iou = runner_up.iou;
  out->fit_rms_m = best.rms_m;

  if (best_class != models::ShapeClass::kUnknown && matches(best)) {
    // A library shape: its body frame, the yaw reduced to (-pi/n, pi/n] of its symmetry.
    const models::ShapeDef& def = models::GetShape(best_class);
    out->shape_class = best_class;
    out->X_WO = best.pose;
    if (def.symmetry_order == 0) {
      out->X_WO.yaw_rad = 0.0;
    } else if (def.symmetry_order > 1) {
      const double period = 2.0 * models::kPi / def.symmetry_order;
      out->X_WO.yaw_rad = std::remainder(best.pose.yaw_rad, period);
    }
    out->footprint_O = def.cross_section_B;
    return;
  }
  // Unknown: the measured outline in a frame at the centroid along the principal axis.
  out->shape_class = models::ShapeClass::kUnknown;
  out->X_WO = {centroid.x(), centroid.y(), ratio > 1.05 ? axis : 0.0};
  MeasuredOutline(cells, out->X_WO, scratch, &out->footprint_O);
}

void InstanceFitStage::MeasuredOutline(std::span<const std::int32_t> cells, const models::Pose2& X_WO, Scratch* scratch,
                                       models::Footprint* footprint_O) const {
  const int rows = grid_.rows, cols = grid_.cols;
  const double cell_area = grid_.resolution_m * grid_.resolution_m;
  std::int32_t* work = scratch->work.data();
  std::copy(cells.begin(), cells.end(), work);
  Vec2* pts = scratch->points.data();
  Vec2* hull = pts + (rows + cols + 4) * 2;

  // Hull of a cell range from each row's extreme cells (the range is sorted into row-major
  // order first), moved inward by the hull outset.
  auto hull_of = [&](int begin, int end, models::ConvexPolygon* poly) {
    std::sort(work + begin, work + end);
    int n = 0;
    for (int i = begin; i < end;) {
      const int r = work[i] / cols;
      int j = i;
      while (j + 1 < end && work[j + 1] / cols == r) ++j;
      pts[n++] = grid_.CellToWorld(r, work[i] % cols);
      if (j > i) pts[n++] = grid_.CellToWorld(r, work[j] % cols);
      i = j + 1;
    }
    const int h = MonotoneHull({pts, static_cast<std::size_t>(n)}, hull);
    if (h < 3) return false;
    *poly = ReduceAndOffset(hull, h, -config_.hull_outset_m);
    return true;
  };

  // Split at the deepest concavity until every part is solid enough or the parts run out.
  struct Range {
    int begin, end;
  };
  std::array<Range, 2 * models::kMaxFootprintParts> stack{};
  int depth = 0, parts = 0;
  stack[static_cast<std::size_t>(depth++)] = {0, static_cast<int>(cells.size())};
  *footprint_O = models::Footprint{};
  while (depth > 0) {
    const Range range = stack[static_cast<std::size_t>(--depth)];
    models::ConvexPolygon poly;
    if (range.end - range.begin < 3 || !hull_of(range.begin, range.end, &poly)) continue;
    const double solidity = (range.end - range.begin) * cell_area / std::max(poly.Area(), 1e-12);
    const bool room = parts + depth + 2 <= models::kMaxFootprintParts;
    // The deepest concavity: the range's boundary cell farthest inside the hull.
    std::int32_t deepest = -1;
    double deepest_d = 0.0;
    if (solidity < config_.min_solidity && room) {
      const std::uint32_t mark = ++scratch->current;
      for (int i = range.begin; i < range.end; ++i) scratch->stamp[static_cast<std::size_t>(work[i])] = mark;
      for (int i = range.begin; i < range.end; ++i) {
        const int k = work[i], r = k / cols, c = k % cols;
        // Cells off the grid's edge are never read: the edge tests come first.
        const auto at = static_cast<std::size_t>(k), width = static_cast<std::size_t>(cols);
        const bool boundary = r == 0 || c == 0 || r == rows - 1 || c == cols - 1 || scratch->stamp[at - 1] != mark ||
                              scratch->stamp[at + 1] != mark || scratch->stamp[at - width] != mark ||
                              scratch->stamp[at + width] != mark;
        if (!boundary) continue;
        const Vec2 p = grid_.CellToWorld(r, c);
        double inside = std::numeric_limits<double>::max();
        for (int e = 0; e < poly.size(); ++e) {
          const Vec2 &a = poly[e], &b = poly[(e + 1) % poly.size()];
          inside = std::min(inside, Cross(b - a, p - a) / (b - a).norm());
        }
        if (inside > deepest_d) deepest_d = inside, deepest = k;
      }
    }
    if (deepest < 0 || deepest_d < 1.5 * grid_.resolution_m) {
      footprint_O->AddPart(poly);
      ++parts;
      continue;
    }
    // Cut through the deepest point along the direction that leaves the least hull area.
    const Vec2 d0 = grid_.CellToWorld(deepest / cols, deepest % cols);
    double best_area = std::numeric_limits<double>::max();
    Vec2 best_normal = Vec2::UnitX();
    constexpr int kDirections = 8;
    for (int k = 0; k < kDirections; ++k) {
      const double a = models::kPi * k / kDirections;
      const Vec2 normal(std::cos(a), std::sin(a));
      const auto mid = std::partition(work + range.begin, work + range.end, [&](std::int32_t q) {
        return (grid_.CellToWorld(q / cols, q % cols) - d0).dot(normal) < 0.0;
      });
      const int split = static_cast<int>(mid - work);
      models::ConvexPolygon pa, pb;
      if (split - range.begin < 3 || range.end - split < 3) continue;
      if (!hull_of(range.begin, split, &pa) || !hull_of(split, range.end, &pb)) continue;
      if (pa.Area() + pb.Area() < best_area) best_area = pa.Area() + pb.Area(), best_normal = normal;
    }
    if (best_area >= poly.Area()) {
      footprint_O->AddPart(poly);
      ++parts;
      continue;
    }
    const auto mid = std::partition(work + range.begin, work + range.end, [&](std::int32_t q) {
      return (grid_.CellToWorld(q / cols, q % cols) - d0).dot(best_normal) < 0.0;
    });
    const int split = static_cast<int>(mid - work);
    stack[static_cast<std::size_t>(depth++)] = {range.begin, split};
    stack[static_cast<std::size_t>(depth++)] = {split, range.end};
  }
  // A degenerate set (a line of cells) keeps its cells' extent as a box.
  if (footprint_O->num_parts() == 0) {
    Vec2 lo = Vec2::Constant(1e9), hi = Vec2::Constant(-1e9);
    for (std::int32_t k : cells) {
      const Vec2 p = grid_.CellToWorld(k / cols, k % cols);
      lo = lo.cwiseMin(p), hi = hi.cwiseMax(p);
    }
    const double half = 0.5 * grid_.resolution_m;
    footprint_O->AddPart(
        models::ConvexPolygon::Box(0.5 * (lo + hi), 0.5 * (hi.x() - lo.x()) + half, 0.5 * (hi.y() - lo.y()) + half));
  }
  // Parts are in world coordinates; express them in the object frame.
  models::Footprint world = *footprint_O;
  *footprint_O = models::Footprint{};
  const Vec2 p_OW = X_WO.InverseApply(Vec2::Zero());
  const models::Pose2 X_OW{p_OW.x(), p_OW.y(), -X_WO.yaw_rad};
  for (const models::ConvexPolygon& part : world.parts()) footprint_O->AddPart(part.Transformed(X_OW));
}

}  // namespace foresight::perception
