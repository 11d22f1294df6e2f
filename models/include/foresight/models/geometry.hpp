// Planar geometry: SE(2) poses, angles, convex polygons and footprints (unions of convex parts).
// Plain value types with fixed capacity: nothing here allocates, so they can be copied freely in
// hot paths (push model, planner playouts). Frame: world W is the robot base, z up, metres.
#pragma once

#include <Eigen/Core>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <limits>
#include <numbers>
#include <span>

namespace foresight::models {

using Vec2 = Eigen::Vector2d;

inline constexpr double kPi = std::numbers::pi;
inline constexpr double kRadPerDeg = kPi / 180.0;
inline constexpr double kInf = std::numeric_limits<double>::infinity();

// z of the 3-D cross product of two planar vectors: > 0 when b turns left of a.
inline double Cross(const Vec2& a, const Vec2& b) { return a.x() * b.y() - a.y() * b.x(); }

// How many cells of side `cell_m` have their centres, (i + 0.5) * cell_m, within [0, extent_m):
// the row length of a lattice that samples an interval (integer-counted, so no error accumulates).
inline int CellCentresWithin(double extent_m, double cell_m) {
  return std::max(0, static_cast<int>(std::ceil(extent_m / cell_m - 0.5)));
}

// Wraps an angle to (-pi, pi].
double WrapAngle(double angle_rad);

// Smallest rotation between two yaws of an object whose footprint repeats every 2*pi/order
// (order 1: no symmetry; order 0: continuous symmetry, always 0). Result in [0, pi/order].
double SymmetricAngleDistance(double a_rad, double b_rad, int symmetry_order);

// Pose of a body frame B in world W: p_W = R(yaw) * p_B + (x, y).
struct Pose2 {
  double x_m = 0.0;
  double y_m = 0.0;
  double yaw_rad = 0.0;

  Vec2 Translation() const { return {x_m, y_m}; }
  Vec2 Apply(const Vec2& p_B) const;         // p_W of a point given in B
  Vec2 Rotate(const Vec2& v_B) const;        // direction in W of a vector given in B
  Vec2 InverseApply(const Vec2& p_W) const;  // p_B of a point given in W
  Pose2 Compose(const Pose2& X_BC) const;    // X_WC = X_WB * X_BC
};

inline constexpr int kMaxPolygonVertices = 20;

// Convex polygon, vertices counter-clockwise, at most kMaxPolygonVertices.
class ConvexPolygon {
 public:
  ConvexPolygon() = default;

  // Builds from counter-clockwise vertices; more than kMaxPolygonVertices is a programming error.
  static ConvexPolygon FromVertices(std::span<const Vec2> vertices_ccw);
  // Axis-aligned box centred at `center` with the given half extents.
  static ConvexPolygon Box(const Vec2& center, double half_x_m, double half_y_m);
  // Convex hull of a point set (any order); at most kMaxPolygonVertices hull vertices are kept
  // by merging the closest pair, which is exact for every shape the project defines.
  static ConvexPolygon Hull(std::span<const Vec2> points);

  int size() const { return count_; }
  const Vec2& operator[](int i) const { return vertices_[static_cast<std::size_t>(i)]; }
  std::span<const Vec2> vertices() const { return {vertices_.data(), static_cast<std::size_t>(count_)}; }

  double Area() const;
  Vec2 Centroid() const;
  bool Contains(const Vec2& p) const;                  // boundary counts as inside
  double BoundingRadius(const Vec2& about) const;      // farthest vertex from `about`
  ConvexPolygon Transformed(const Pose2& X_WB) const;  // vertices mapped from B to W
  // Distance of the polygon boundary from p along +dir (dir unit): the support value max(v.dir).
  double Support(const Vec2& dir) const;
  // Every edge moved outward by d_m along its normal (d_m < 0: inward), corners kept sharp: the
  // polygon as a body with a collision margin d_m collides. |d_m| must stay well below the
  // polygon's inradius.
  ConvexPolygon Offset(double d_m) const;

 private:
  std::array<Vec2, kMaxPolygonVertices> vertices_{};
  int count_ = 0;
};

// Penetration depth of two convex polygons along the separating-axis minimum (> 0: overlap,
// <= 0: separated by at least -depth along some axis). The axis points from a to b.
struct Overlap {
  double depth_m = 0.0;
  Vec2 axis_ab = Vec2::UnitX();
};
Overlap PolygonOverlap(const ConvexPolygon& a, const ConvexPolygon& b);

inline constexpr int kMaxFootprintParts = 6;

// A planar footprint: the union of up to kMaxFootprintParts convex parts, in the body frame.
class Footprint {
 public:
  Footprint() = default;
  explicit Footprint(const ConvexPolygon& single) { AddPart(single); }

  void AddPart(const ConvexPolygon& part);  // more than kMaxFootprintParts is a programming error
  int num_parts() const { return num_parts_; }
  const ConvexPolygon& part(int i) const { return parts_[static_cast<std::size_t>(i)]; }
  std::span<const ConvexPolygon> parts() const { return {parts_.data(), static_cast<std::size_t>(num_parts_)}; }

  double Area() const;  // sum of part areas (parts must not overlap)
  bool Contains(const Vec2& p) const;
  double BoundingRadius() const;  // about the body origin
  Footprint Transformed(const Pose2& X_WB) const;
  // Every part offset by d_m (ConvexPolygon::Offset). Parts that touched overlap afterwards by a
  // strip 2 d_m wide, as the child shapes of a Bullet compound with a margin do.
  Footprint Offset(double d_m) const;

 private:
  std::array<ConvexPolygon, kMaxFootprintParts> parts_{};
  int num_parts_ = 0;
};

// Largest penetration between any part of a and any part of b (<= 0 when disjoint).
double FootprintOverlapDepth(const Footprint& a_W, const Footprint& b_W);

}  // namespace foresight::models
