#include "foresight/models/shapes.hpp"

#include <gtest/gtest.h>
#include <Eigen/Geometry>

namespace foresight::models {
namespace {

TEST(Shapes, PublishedDimensions) {
  EXPECT_NEAR(GetShape(ShapeClass::kCube).cross_section_B.Area(), 0.045 * 0.045, 1e-12);
  EXPECT_NEAR(GetShape(ShapeClass::kRect).cross_section_B.Area(), 0.045 * 0.09, 1e-12);
  EXPECT_NEAR(GetShape(ShapeClass::kHalfCube).cross_section_B.Area(), 0.0225 * 0.045, 1e-12);
  EXPECT_NEAR(GetShape(ShapeClass::kTriangle).cross_section_B.Area(), 0.5 * 0.045 * 0.09, 1e-12);
  // Polygonal circles: within 3% of the true areas.
  EXPECT_NEAR(GetShape(ShapeClass::kCylinder).cross_section_B.Area(), kPi * 0.022 * 0.022, 0.03 * kPi * 0.022 * 0.022);
  EXPECT_NEAR(GetShape(ShapeClass::kHalfCylinder).cross_section_B.Area(), 0.5 * kPi * 0.022 * 0.022,
              0.03 * 0.5 * kPi * 0.022 * 0.022);
  for (const ShapeDef& s : BuiltinShapes()) {
    EXPECT_DOUBLE_EQ(s.height_m, 0.045) << s.name;
    EXPECT_DOUBLE_EQ(s.mass_kg, 0.1) << s.name;
  }
}

TEST(Shapes, PrimitivesWhereTheShapeAllows) {
  EXPECT_EQ(GetShape(ShapeClass::kCube).primitive, PrimitiveKind::kBox);
  EXPECT_EQ(GetShape(ShapeClass::kRect).primitive, PrimitiveKind::kBox);
  EXPECT_EQ(GetShape(ShapeClass::kHalfCube).primitive, PrimitiveKind::kBox);
  EXPECT_EQ(GetShape(ShapeClass::kCylinder).primitive, PrimitiveKind::kCylinder);
  EXPECT_EQ(GetShape(ShapeClass::kTriangle).primitive, PrimitiveKind::kConvexPrism);
  EXPECT_EQ(GetShape(ShapeClass::kConcave).primitive, PrimitiveKind::kCompoundOfPrisms);
}

TEST(Shapes, ConcaveBlockHasItsNotchOnPlusY) {
  const Footprint& f = GetShape(ShapeClass::kConcave).cross_section_B;
  EXPECT_GT(f.num_parts(), 1);
  EXPECT_TRUE(f.Contains(Vec2(0.0, -0.02)));  // the bridge
  EXPECT_FALSE(f.Contains(Vec2(0.0, 0.01)));  // inside the notch
  EXPECT_TRUE(f.Contains(Vec2(0.04, 0.02)));  // a wing
  // Parts touch but do not overlap.
  for (int i = 0; i < f.num_parts(); ++i) {
    for (int j = i + 1; j < f.num_parts(); ++j) EXPECT_LT(PolygonOverlap(f.part(i), f.part(j)).depth_m, 1e-9);
  }
  // 90 x 45 mm minus a notch of about 35-49 mm by 17-24 mm.
  EXPECT_GT(f.Area(), 0.09 * 0.045 - 0.049 * 0.024);
  EXPECT_LT(f.Area(), 0.09 * 0.045 - 0.035 * 0.017);
}

TEST(Shapes, FileNamesMapToClasses) {
  EXPECT_EQ(ShapeClassFromFileName("half-cylinder.urdf"), ShapeClass::kHalfCylinder);
  EXPECT_EQ(ShapeClassFromFileName("sphere.urdf"), std::nullopt);
}

TEST(ProjectedFootprint, UprightIsTheCrossSection) {
  const ShapeDef& rect = GetShape(ShapeClass::kRect);
  const Footprint f = ProjectedFootprint(rect.cross_section_B, rect.height_m, Eigen::Matrix3d::Identity());
  EXPECT_NEAR(f.Area(), rect.cross_section_B.Area(), 1e-12);
}

TEST(ProjectedFootprint, CylinderOnItsSideIsARectangle) {
  const ShapeDef& cyl = GetShape(ShapeClass::kCylinder);
  const Eigen::Matrix3d R = Eigen::AngleAxisd(kPi / 2, Eigen::Vector3d::UnitX()).toRotationMatrix();
  const Footprint f = ProjectedFootprint(cyl.cross_section_B, cyl.height_m, R);
  EXPECT_NEAR(f.Area(), 0.044 * 0.045, 1e-9);
}

TEST(SplitYaw, RecoversYawAndTilt) {
  const Eigen::Matrix3d tilt = Eigen::AngleAxisd(kPi / 2, Eigen::Vector3d::UnitX()).toRotationMatrix();
  const Eigen::Matrix3d R = Eigen::AngleAxisd(0.7, Eigen::Vector3d::UnitZ()).toRotationMatrix() * tilt;
  const YawTilt s = SplitYaw(R);
  EXPECT_NEAR(s.yaw_rad, 0.7, 1e-12);
  EXPECT_TRUE(s.R_tilt.isApprox(tilt, 1e-12));
}

}  // namespace
}  // namespace foresight::models
