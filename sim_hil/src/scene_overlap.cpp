#include "scene_overlap.hpp"

#include "foresight/models/geometry.hpp"
#include "foresight/models/shapes.hpp"
#include "foresight/sim_hil/reference_world.hpp"

#include <Eigen/Geometry>

#include <algorithm>
#include <array>

namespace foresight::sim_hil {
namespace {

using Vec3 = Eigen::Vector3d;

// One convex prism part of a body in the world frame: its vertices, and the directions of its
// face normals and of its edges (the candidate separating axes).
struct WorldPart {
  std::array<Vec3, 2 * models::kMaxPolygonVertices> p_W{};
  std::array<Vec3, models::kMaxPolygonVertices + 1> face_normals_W{};
  std::array<Vec3, models::kMaxPolygonVertices + 1> edges_W{};
  int num_vertices = 0, num_directions = 0;
};

// Part `part` of the object's shape, extruded over its height about the body origin.
WorldPart MakeWorldPart(const models::ShapeDef& shape, int part, const Eigen::Matrix3d& R_WB, const Vec3& p_W) {
  const models::ConvexPolygon& polygon = shape.cross_section_B.part(part);
  WorldPart out;
  const int n = polygon.size();
  for (int k = 0; k < n; ++k) {
    const models::Vec2 v = polygon[k], edge = polygon[(k + 1) % n] - v;
    for (const double z_B : {-0.5 * shape.height_m, 0.5 * shape.height_m}) {
      out.p_W[static_cast<std::size_t>(out.num_vertices++)] = R_WB * Vec3(v.x(), v.y(), z_B) + p_W;
    }
    out.face_normals_W[static_cast<std::size_t>(k)] = R_WB * Vec3(edge.y(), -edge.x(), 0.0);
    out.edges_W[static_cast<std::size_t>(k)] = R_WB * Vec3(edge.x(), edge.y(), 0.0);
  }
  out.face_normals_W[static_cast<std::size_t>(n)] = R_WB.col(2);  // the caps
  out.edges_W[static_cast<std::size_t>(n)] = R_WB.col(2);         // the vertical edges
  out.num_directions = n + 1;
  return out;
}

// The overlap of the two parts' projections on `axis` (any length; < 0: a gap along it).
double OverlapAlong(const WorldPart& a, const WorldPart& b, const Vec3& axis) {
  const auto range = [&](const WorldPart& p) {
    double lo = models::kInf, hi = -models::kInf;
    for (int i = 0; i < p.num_vertices; ++i) {
      const double s = axis.dot(p.p_W[static_cast<std::size_t>(i)]);
      lo = std::min(lo, s), hi = std::max(hi, s);
    }
    return std::pair{lo, hi};
  };
  const auto [a_lo, a_hi] = range(a);
  const auto [b_lo, b_hi] = range(b);
  return std::min(a_hi - b_lo, b_hi - a_lo);
}

// Minimum translation depth of two convex parts: the smallest overlap over the face normals of
// both and the cross products of their edges (for convex polyhedra, a gap on any axis separates).
double PartDepth_m(const WorldPart& a, const WorldPart& b) {
  double depth = models::kInf;
  const auto test = [&](const Vec3& axis) {
    const double length = axis.norm();
    if (length > 1e-12) depth = std::min(depth, OverlapAlong(a, b, axis / length));
  };
  for (int i = 0; i < a.num_directions; ++i) test(a.face_normals_W[static_cast<std::size_t>(i)]);
  for (int j = 0; j < b.num_directions; ++j) test(b.face_normals_W[static_cast<std::size_t>(j)]);
  for (int i = 0; i < a.num_directions && depth > 0.0; ++i) {
    for (int j = 0; j < b.num_directions; ++j) {
      test(a.edges_W[static_cast<std::size_t>(i)].cross(b.edges_W[static_cast<std::size_t>(j)]));
    }
  }
  return depth;
}

// The radius of a sphere about the body origin that holds the whole prism.
double BoundingRadius_m(const models::ShapeDef& shape) {
  return std::hypot(shape.cross_section_B.BoundingRadius(), 0.5 * shape.height_m);
}

}  // namespace

double InterpenetrationDepth_m(const SceneObject& a, const SceneObject& b) {
  const models::ShapeDef& shape_a = models::GetShape(a.shape);
  const models::ShapeDef& shape_b = models::GetShape(b.shape);
  const double gap_m = (a.p_W - b.p_W).norm() - BoundingRadius_m(shape_a) - BoundingRadius_m(shape_b);
  if (gap_m > 0.0) return -gap_m;  // the bounding spheres are apart
  const Eigen::Matrix3d R_a = QuaternionFromRpy(a.rpy_rad).toRotationMatrix();
  const Eigen::Matrix3d R_b = QuaternionFromRpy(b.rpy_rad).toRotationMatrix();
  double depth = -models::kInf;
  for (int i = 0; i < shape_a.cross_section_B.num_parts(); ++i) {
    const WorldPart part_a = MakeWorldPart(shape_a, i, R_a, a.p_W);
    for (int j = 0; j < shape_b.cross_section_B.num_parts(); ++j) {
      depth = std::max(depth, PartDepth_m(part_a, MakeWorldPart(shape_b, j, R_b, b.p_W)));
    }
  }
  return depth;
}

}  // namespace foresight::sim_hil
