#include "foresight/models/shapes.hpp"

#include <cassert>
#include <cmath>

namespace foresight::models {
namespace {

constexpr double kHeight = 0.045;

ShapeDef BoxShape(ShapeClass c, std::string_view name, std::string_view file, double half_x, double half_y,
                  int symmetry) {
  ShapeDef s;
  s.shape_class = c;
  s.name = name;
  s.file_name = file;
  s.height_m = kHeight;
  s.symmetry_order = symmetry;
  s.primitive = PrimitiveKind::kBox;
  s.box = {Vec2::Zero(), half_x, half_y};
  s.cross_section_B = Footprint(ConvexPolygon::Box(Vec2::Zero(), half_x, half_y));
  return s;
}

// Regular polygon approximating a circle, for footprints and rendering (Bullet uses the exact
// cylinder); vertices at the circle, so the area error is below 3% at 16 sides.
ConvexPolygon CirclePolygon(double radius_m, int sides) {
  std::array<Vec2, kMaxPolygonVertices> v{};
  for (int i = 0; i < sides; ++i) {
    const double a = 2.0 * kPi * i / sides;
    v[static_cast<std::size_t>(i)] = radius_m * Vec2(std::cos(a), std::sin(a));
  }
  return ConvexPolygon::FromVertices({v.data(), static_cast<std::size_t>(sides)});
}

std::array<ShapeDef, kNumBuiltinShapes> MakeShapes() {
  std::array<ShapeDef, kNumBuiltinShapes> shapes;
  shapes[0] = BoxShape(ShapeClass::kCube, "cube", "cube.urdf", 0.0225, 0.0225, 4);
  shapes[1] = BoxShape(ShapeClass::kRect, "rect", "rect.urdf", 0.0225, 0.045, 2);
  shapes[2] = BoxShape(ShapeClass::kHalfCube, "half-cube", "half-cube.urdf", 0.01125, 0.0225, 2);

  ShapeDef& cyl = shapes[3];
  cyl.shape_class = ShapeClass::kCylinder;
  cyl.name = "cylinder";
  cyl.file_name = "cylinder.urdf";
  cyl.symmetry_order = 0;
  cyl.primitive = PrimitiveKind::kCylinder;
  cyl.cylinder_radius_m = 0.022;
  cyl.cross_section_B = Footprint(CirclePolygon(0.022, 16));

  // Half disc r = 22 mm: flat face at y = +0.011, arc towards -y (bounding-box centre origin).
  ShapeDef& half_cyl = shapes[4];
  half_cyl.shape_class = ShapeClass::kHalfCylinder;
  half_cyl.name = "half-cylinder";
  half_cyl.file_name = "half-cylinder.urdf";
  half_cyl.symmetry_order = 1;
  half_cyl.primitive = PrimitiveKind::kConvexPrism;
  {
    constexpr int kArcSegments = 12;
    std::array<Vec2, kArcSegments + 1> v{};
    for (int i = 0; i <= kArcSegments; ++i) {
      const double a = kPi + kPi * i / kArcSegments;  // from (-r, 0) through (0, -r) to (r, 0)
      v[static_cast<std::size_t>(i)] = Vec2(0.022 * std::cos(a), 0.011 + 0.022 * std::sin(a));
    }
    half_cyl.cross_section_B = Footprint(ConvexPolygon::FromVertices(v));
  }

  ShapeDef& tri = shapes[5];
  tri.shape_class = ShapeClass::kTriangle;
  tri.name = "triangle";
  tri.file_name = "triangle.urdf";
  tri.symmetry_order = 1;
  tri.primitive = PrimitiveKind::kConvexPrism;
  {
    const std::array<Vec2, 3> v = {Vec2(0.0225, -0.045), Vec2(0.0225, 0.045), Vec2(-0.0225, 0.0)};
    tri.cross_section_B = Footprint(ConvexPolygon::FromVertices(v));
  }

  // 90 x 45 mm block with a cradle-shaped notch on its +y side (35 mm wide at depth 16.5 mm,
  // 49 mm at the face, 23.8 mm deep at the centre), as the six convex parts of concave.obj.
  ShapeDef& concave = shapes[6];
  concave.shape_class = ShapeClass::kConcave;
  concave.name = "concave";
  concave.file_name = "concave.urdf";
  concave.symmetry_order = 1;
  concave.primitive = PrimitiveKind::kCompoundOfPrisms;
  for (double m : {1.0, -1.0}) {
    // Right half (m = 1) and its mirror image; mirrored vertex lists are reversed to stay CCW.
    const std::array<std::array<Vec2, 5>, 3> right = {{
        {Vec2(0.0175, -0.0225), Vec2(0.045, -0.0225), Vec2(0.045, 0.0225), Vec2(0.0246, 0.0225), Vec2(0.0175, 0.0060)},
        {Vec2(0.0094, -0.0225), Vec2(0.0175, -0.0225), Vec2(0.0175, 0.0060), Vec2(0.0094, 0.0006),
         Vec2(0.0094, 0.0006)},
        {Vec2(0.0, -0.0225), Vec2(0.0094, -0.0225), Vec2(0.0094, 0.0006), Vec2(0.0, -0.0013), Vec2(0.0, -0.0013)},
    }};
    const std::array<int, 3> sizes = {5, 4, 4};
    for (std::size_t k = 0; k < 3; ++k) {
      std::array<Vec2, 5> v{};
      const auto n = static_cast<std::size_t>(sizes[k]);
      for (std::size_t i = 0; i < n; ++i) {
        const Vec2& q = right[k][m > 0 ? i : n - 1 - i];
        v[i] = Vec2(m * q.x(), q.y());
      }
      concave.cross_section_B.AddPart(ConvexPolygon::FromVertices({v.data(), n}));
    }
  }
  return shapes;
}

const std::array<ShapeDef, kNumBuiltinShapes>& Shapes() {
  static const std::array<ShapeDef, kNumBuiltinShapes> shapes = MakeShapes();
  return shapes;
}

}  // namespace

std::span<const ShapeDef> BuiltinShapes() { return Shapes(); }

const ShapeDef& GetShape(ShapeClass shape_class) {
  assert(shape_class != ShapeClass::kUnknown);
  return Shapes()[static_cast<std::size_t>(shape_class)];
}

const char* ShapeClassName(ShapeClass shape_class) {
  return shape_class == ShapeClass::kUnknown ? "unknown" : GetShape(shape_class).name.data();
}

std::optional<ShapeClass> ShapeClassFromFileName(std::string_view file_name) {
  for (const ShapeDef& s : Shapes()) {
    if (s.file_name == file_name) return s.shape_class;
  }
  return std::nullopt;
}

PrismVertices MakePrismVertices(const Footprint& cross_section_B, double height_m) {
  PrismVertices out;
  int n = 0;
  for (int p = 0; p < cross_section_B.num_parts(); ++p) {
    out.offsets[static_cast<std::size_t>(p)] = n;
    for (const Vec2& v : cross_section_B.part(p).vertices()) {
      out.p_B[static_cast<std::size_t>(n++)] = {v.x(), v.y(), -0.5 * height_m};
      out.p_B[static_cast<std::size_t>(n++)] = {v.x(), v.y(), 0.5 * height_m};
    }
  }
  out.num_parts = cross_section_B.num_parts();
  out.offsets[static_cast<std::size_t>(out.num_parts)] = n;
  return out;
}

Footprint ProjectedFootprint(const Footprint& cross_section_B, double height_m, const Eigen::Matrix3d& R_tilt) {
  const PrismVertices prism = MakePrismVertices(cross_section_B, height_m);
  Footprint out;
  for (int p = 0; p < prism.num_parts; ++p) {
    std::array<Vec2, 2 * kMaxPolygonVertices> projected{};
    std::size_t n = 0;
    for (int i = prism.offsets[static_cast<std::size_t>(p)]; i < prism.offsets[static_cast<std::size_t>(p) + 1]; ++i) {
      const Eigen::Vector3d q = R_tilt * prism.p_B[static_cast<std::size_t>(i)];
      projected[n++] = q.head<2>();
    }
    out.AddPart(ConvexPolygon::Hull({projected.data(), n}));
  }
  return out;
}

YawTilt SplitYaw(const Eigen::Matrix3d& R) {
  YawTilt out;
  // ZYX yaw from the body x axis; when that axis is near vertical, from the body y axis.
  if (std::hypot(R(0, 0), R(1, 0)) > 0.1) {
    out.yaw_rad = std::atan2(R(1, 0), R(0, 0));
  } else {
    out.yaw_rad = WrapAngle(std::atan2(R(1, 1), R(0, 1)) - 0.5 * kPi);
  }
  const double c = std::cos(out.yaw_rad), s = std::sin(out.yaw_rad);
  Eigen::Matrix3d Rz_inv;
  Rz_inv << c, s, 0, -s, c, 0, 0, 0, 1;
  out.R_tilt = Rz_inv * R;
  return out;
}

}  // namespace foresight::models
