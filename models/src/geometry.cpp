#include "foresight/models/geometry.hpp"

#include <algorithm>
#include <cassert>
#include <limits>

namespace foresight::models {

double WrapAngle(double angle_rad) {
  double a = std::remainder(angle_rad, 2.0 * kPi);
  if (a <= -kPi) a += 2.0 * kPi;
  return a;
}

double SymmetricAngleDistance(double a_rad, double b_rad, int symmetry_order) {
  if (symmetry_order == 0) return 0.0;
  const double period = 2.0 * kPi / symmetry_order;
  return std::abs(std::remainder(a_rad - b_rad, period));
}

Vec2 Pose2::Rotate(const Vec2& v_B) const {
  const double c = std::cos(yaw_rad), s = std::sin(yaw_rad);
  return {c * v_B.x() - s * v_B.y(), s * v_B.x() + c * v_B.y()};
}

Vec2 Pose2::Apply(const Vec2& p_B) const { return Rotate(p_B) + Translation(); }

Vec2 Pose2::InverseApply(const Vec2& p_W) const {
  const double c = std::cos(yaw_rad), s = std::sin(yaw_rad);
  const Vec2 d = p_W - Translation();
  return {c * d.x() + s * d.y(), -s * d.x() + c * d.y()};
}

Pose2 Pose2::Compose(const Pose2& X_BC) const {
  const Vec2 p = Apply(X_BC.Translation());
  return {p.x(), p.y(), WrapAngle(yaw_rad + X_BC.yaw_rad)};
}

ConvexPolygon ConvexPolygon::FromVertices(std::span<const Vec2> vertices_ccw) {
  assert(vertices_ccw.size() <= static_cast<std::size_t>(kMaxPolygonVertices));
  ConvexPolygon poly;
  for (const Vec2& v : vertices_ccw) poly.vertices_[static_cast<std::size_t>(poly.count_++)] = v;
  return poly;
}

ConvexPolygon ConvexPolygon::Box(const Vec2& center, double half_x_m, double half_y_m) {
  const std::array<Vec2, 4> v = {center + Vec2(-half_x_m, -half_y_m), center + Vec2(half_x_m, -half_y_m),
                                 center + Vec2(half_x_m, half_y_m), center + Vec2(-half_x_m, half_y_m)};
  return FromVertices(v);
}

ConvexPolygon ConvexPolygon::Offset(double d_m) const {
  // Each vertex moves along its corner's bisector so that both adjacent edges move by d_m.
  ConvexPolygon out;
  out.count_ = count_;
  for (int i = 0; i < count_; ++i) {
    const Vec2& prev = (*this)[(i + count_ - 1) % count_];
    const Vec2& cur = (*this)[i];
    const Vec2& next = (*this)[(i + 1) % count_];
    Vec2 e0 = cur - prev, e1 = next - cur;
    if (e0.squaredNorm() < 1e-24) e0 = e1;  // a repeated vertex takes its other edge's normal
    if (e1.squaredNorm() < 1e-24) e1 = e0;
    e0.normalize(), e1.normalize();
    const Vec2 n0(e0.y(), -e0.x()), n1(e1.y(), -e1.x());  // outward normals of a CCW polygon
    out.vertices_[static_cast<std::size_t>(i)] = cur + (n0 + n1) * (d_m / std::max(1.0 + n0.dot(n1), 1e-3));
  }
  return out;
}

ConvexPolygon ConvexPolygon::Hull(std::span<const Vec2> points) {
  // Andrew's monotone chain over a bounded local copy (no heap).
  constexpr std::size_t kMaxPoints = 256;
  std::array<Vec2, kMaxPoints> pts{};
  const std::size_t n = std::min(points.size(), kMaxPoints);
  std::copy_n(points.begin(), n, pts.begin());
  std::sort(pts.begin(), pts.begin() + static_cast<std::ptrdiff_t>(n),
            [](const Vec2& a, const Vec2& b) { return a.x() < b.x() || (a.x() == b.x() && a.y() < b.y()); });
  std::array<Vec2, 2 * kMaxPoints> hull{};
  std::size_t k = 0;
  constexpr double kCollinear = 1e-12;
  for (std::size_t i = 0; i < n; ++i) {
    while (k >= 2 && Cross(hull[k - 1] - hull[k - 2], pts[i] - hull[k - 2]) <= kCollinear) --k;
    hull[k++] = pts[i];
  }
  const std::size_t lower_size = k + 1;
  for (std::size_t i = n; i >= 2; --i) {
    const Vec2& p = pts[i - 2];  // walks pts[n-2] .. pts[0] for the upper chain
    while (k >= lower_size && Cross(hull[k - 1] - hull[k - 2], p - hull[k - 2]) <= kCollinear) --k;
    hull[k++] = p;
  }
  if (k > 1) --k;  // last point repeats the first
  // Merge the closest neighbouring pair until the hull fits the fixed capacity.
  while (k > static_cast<std::size_t>(kMaxPolygonVertices)) {
    std::size_t best = 0;
    double best_d = std::numeric_limits<double>::max();
    for (std::size_t i = 0; i < k; ++i) {
      const double d = (hull[(i + 1) % k] - hull[i]).squaredNorm();
      if (d < best_d) best_d = d, best = i;
    }
    hull[best] = 0.5 * (hull[best] + hull[(best + 1) % k]);
    std::copy(hull.begin() + static_cast<std::ptrdiff_t>(best + 2), hull.begin() + static_cast<std::ptrdiff_t>(k),
              hull.begin() + static_cast<std::ptrdiff_t>(best + 1));
    --k;
  }
  return FromVertices({hull.data(), k});
}

double ConvexPolygon::Area() const {
  double twice = 0.0;
  for (int i = 0; i < count_; ++i) twice += Cross((*this)[i], (*this)[(i + 1) % count_]);
  return 0.5 * twice;
}

Vec2 ConvexPolygon::Centroid() const {
  Vec2 c = Vec2::Zero();
  double twice_area = 0.0;
  for (int i = 0; i < count_; ++i) {
    const Vec2& a = (*this)[i];
    const Vec2& b = (*this)[(i + 1) % count_];
    const double w = Cross(a, b);
    c += w * (a + b);
    twice_area += w;
  }
  return twice_area != 0.0 ? Vec2(c / (3.0 * twice_area)) : Vec2((*this)[0]);
}

bool ConvexPolygon::Contains(const Vec2& p) const {
  for (int i = 0; i < count_; ++i) {
    if (Cross((*this)[(i + 1) % count_] - (*this)[i], p - (*this)[i]) < -1e-12) return false;
  }
  return count_ > 0;
}

double ConvexPolygon::BoundingRadius(const Vec2& about) const {
  double r2 = 0.0;
  for (const Vec2& v : vertices()) r2 = std::max(r2, (v - about).squaredNorm());
  return std::sqrt(r2);
}

ConvexPolygon ConvexPolygon::Transformed(const Pose2& X_WB) const {
  ConvexPolygon out = *this;
  for (int i = 0; i < count_; ++i) out.vertices_[static_cast<std::size_t>(i)] = X_WB.Apply((*this)[i]);
  return out;
}

double ConvexPolygon::Support(const Vec2& dir) const {
  double s = -std::numeric_limits<double>::max();
  for (const Vec2& v : vertices()) s = std::max(s, v.dot(dir));
  return s;
}

Overlap PolygonOverlap(const ConvexPolygon& a, const ConvexPolygon& b) {
  // Separating-axis test over both polygons' edge normals; keep the axis of least penetration.
  Overlap best{std::numeric_limits<double>::max(), Vec2::UnitX()};
  auto test_edges = [&best](const ConvexPolygon& p, const ConvexPolygon& q, double sign) {
    for (int i = 0; i < p.size(); ++i) {
      const Vec2 e = p[(i + 1) % p.size()] - p[i];
      const double len = e.norm();
      if (len < 1e-12) continue;
      const Vec2 n(e.y() / len, -e.x() / len);  // outward normal of a CCW polygon
      const double depth = p.Support(n) + q.Support(-n);
      if (depth < best.depth_m) best = {depth, sign * n};
    }
  };
  test_edges(a, b, 1.0);
  test_edges(b, a, -1.0);
  return best;
}

void Footprint::AddPart(const ConvexPolygon& part) {
  assert(num_parts_ < kMaxFootprintParts);
  parts_[static_cast<std::size_t>(num_parts_++)] = part;
}

double Footprint::Area() const {
  double a = 0.0;
  for (const ConvexPolygon& p : parts()) a += p.Area();
  return a;
}

bool Footprint::Contains(const Vec2& p) const {
  return std::any_of(parts().begin(), parts().end(), [&p](const ConvexPolygon& q) { return q.Contains(p); });
}

double Footprint::BoundingRadius() const {
  double r = 0.0;
  for (const ConvexPolygon& p : parts()) r = std::max(r, p.BoundingRadius(Vec2::Zero()));
  return r;
}

Footprint Footprint::Transformed(const Pose2& X_WB) const {
  Footprint out;
  for (const ConvexPolygon& p : parts()) out.AddPart(p.Transformed(X_WB));
  return out;
}

Footprint Footprint::Offset(double d_m) const {
  Footprint out;
  for (const ConvexPolygon& p : parts()) out.AddPart(p.Offset(d_m));
  return out;
}

double FootprintOverlapDepth(const Footprint& a_W, const Footprint& b_W) {
  double depth = -std::numeric_limits<double>::max();
  for (const ConvexPolygon& pa : a_W.parts()) {
    for (const ConvexPolygon& pb : b_W.parts()) depth = std::max(depth, PolygonOverlap(pa, pb).depth_m);
  }
  return depth;
}

}  // namespace foresight::models
