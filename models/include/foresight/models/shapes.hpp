// The block shapes of the published benchmark (docs/published-setup.md, block footprints), defined
// from their dimensions and shared by the reference world (Bullet bodies, rendering) and the planar
// model (footprints). Every block is a right prism: a planar cross-section (union of convex parts)
// extruded over z in [-height/2, +height/2] of the body frame, whose origin is the bounding-box
// centre.
#pragma once

#include "foresight/models/geometry.hpp"

#include <Eigen/Core>

#include <optional>
#include <span>
#include <string_view>

namespace foresight::models {

enum class ShapeClass : std::uint8_t {
  kCube,
  kRect,
  kHalfCube,
  kCylinder,
  kHalfCylinder,
  kTriangle,
  kConcave,
  kUnknown,  // a measured polygon (perception); never in a scene file
};
inline constexpr int kNumBuiltinShapes = 7;

// How the reference world builds the body: primitives wherever the shape allows
// (docs/published-setup.md, reference costs); convex hulls (one per cross-section part) otherwise.
enum class PrimitiveKind : std::uint8_t { kBox, kCylinder, kConvexPrism, kCompoundOfPrisms };

struct BoxPart {
  Vec2 center_B = Vec2::Zero();
  double half_x_m = 0.0;
  double half_y_m = 0.0;
};

struct ShapeDef {
  ShapeClass shape_class = ShapeClass::kUnknown;
  std::string_view name;       // "cube"
  std::string_view file_name;  // "cube.urdf", as scene files name it
  double height_m = 0.045;
  double mass_kg = 0.1;
  // The block's own friction coefficients; Bullet multiplies the two bodies' values.
  double lateral_friction = 0.5;
  double rolling_friction = 0.001;
  double spinning_friction = 0.001;
  // Rotational symmetry of the footprint: n-fold (1: none), 0: continuous (cylinder).
  int symmetry_order = 1;
  Footprint cross_section_B;  // the prism's cross-section in the body frame
  PrimitiveKind primitive = PrimitiveKind::kConvexPrism;
  double cylinder_radius_m = 0.0;  // kCylinder
  BoxPart box{};                   // kBox
  // kConvexPrism and kCompoundOfPrisms use cross_section_B's parts.
};

// The 7 published shapes, indexed by ShapeClass.
std::span<const ShapeDef> BuiltinShapes();
const ShapeDef& GetShape(ShapeClass shape_class);  // kUnknown is a programming error
// The shape's name ("cube", ...), "unknown" for kUnknown; null-terminated, for messages.
const char* ShapeClassName(ShapeClass shape_class);
// Maps a scene file's shape name ("cube.urdf") to its class; nullopt when unknown.
std::optional<ShapeClass> ShapeClassFromFileName(std::string_view file_name);

// The prism's vertices in the body frame (each cross-section part's vertices at -h/2 and +h/2),
// part by part: part i occupies [offsets[i], offsets[i+1]).
struct PrismVertices {
  std::array<Eigen::Vector3d, 2 * kMaxPolygonVertices * kMaxFootprintParts> p_B{};
  std::array<int, kMaxFootprintParts + 1> offsets{};
  int num_parts = 0;
};
PrismVertices MakePrismVertices(const Footprint& cross_section_B, double height_m);

// Footprint on the table of a body whose orientation is R_WB = Rz(yaw) * R_tilt: the union of
// each convex part's projection onto the xy-plane, in the yawed frame (the yaw removed). For a
// block standing on its base (R_tilt = identity) this is the cross-section itself.
Footprint ProjectedFootprint(const Footprint& cross_section_B, double height_m, const Eigen::Matrix3d& R_tilt);

// Splits a rotation into yaw and tilt, R = Rz(yaw) * R_tilt, with yaw the ZYX Euler yaw.
struct YawTilt {
  double yaw_rad = 0.0;
  Eigen::Matrix3d R_tilt = Eigen::Matrix3d::Identity();
};
YawTilt SplitYaw(const Eigen::Matrix3d& R);

}  // namespace foresight::models
