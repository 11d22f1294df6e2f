#include "foresight/models/world_state.hpp"

#include <gtest/gtest.h>
#include <Eigen/Geometry>

namespace foresight::models {
namespace {

TEST(MakeObjectModel, UprightBlockKeepsItsCrossSectionAndYaw) {
  double yaw = 0.0;
  const Eigen::Matrix3d R = Eigen::AngleAxisd(0.4, Eigen::Vector3d::UnitZ()).toRotationMatrix();
  const ObjectModel m = MakeObjectModel(ShapeClass::kRect, R, &yaw);
  EXPECT_NEAR(yaw, 0.4, 1e-12);
  EXPECT_FALSE(m.tilted);
  EXPECT_EQ(m.symmetry_order, 2);
  EXPECT_NEAR(m.height_m, 0.045, 1e-12);
  EXPECT_NEAR(m.footprint_B.Area(), 0.045 * 0.09, 1e-12);
}

TEST(MakeObjectModel, CylinderOnItsSideIsATiltedRectangle) {
  const Eigen::Matrix3d R = Eigen::AngleAxisd(kPi / 2, Eigen::Vector3d::UnitX()).toRotationMatrix();
  const ObjectModel m = MakeObjectModel(ShapeClass::kCylinder, R, nullptr);
  EXPECT_TRUE(m.tilted);
  EXPECT_NEAR(m.height_m, 0.044, 1e-9);
  EXPECT_NEAR(m.footprint_B.Area(), 0.044 * 0.045, 1e-9);
}

TEST(MakeObjectModel, HalfCubeRolledOntoItsSideKeepsItsFootprint) {
  const Eigen::Matrix3d R = Eigen::AngleAxisd(-kPi / 2, Eigen::Vector3d::UnitX()).toRotationMatrix();
  const ObjectModel m = MakeObjectModel(ShapeClass::kHalfCube, R, nullptr);
  EXPECT_NEAR(m.footprint_B.Area(), 0.0225 * 0.045, 1e-9);
  EXPECT_NEAR(m.height_m, 0.045, 1e-9);
}

TEST(MakeUnknownObjectModel, IsJustItsPolygon) {
  const ObjectModel m = MakeUnknownObjectModel(Footprint(ConvexPolygon::Box(Vec2::Zero(), 0.03, 0.01)), 0.02);
  EXPECT_EQ(m.shape_class, ShapeClass::kUnknown);
  EXPECT_NEAR(m.bounding_radius_m, std::hypot(0.03, 0.01), 1e-12);
}

TEST(WithCollisionMargin, ACubeWithOneMillimetreCollidesAsA47MillimetreOne) {
  const ObjectModel cube = MakeObjectModel(ShapeClass::kCube, Eigen::Matrix3d::Identity(), nullptr);
  const ObjectModel grown = WithCollisionMargin(cube, 0.001);
  EXPECT_NEAR(grown.footprint_B.Area(), 0.047 * 0.047, 1e-12);
  EXPECT_NEAR(grown.height_m, 0.047, 1e-12);
  EXPECT_NEAR(grown.bounding_radius_m, std::hypot(0.0235, 0.0235), 1e-12);
  EXPECT_EQ(grown.shape_class, ShapeClass::kCube);
  // No margin: the very same model.
  const ObjectModel same = WithCollisionMargin(cube, 0.0);
  EXPECT_EQ(same.footprint_B.Area(), cube.footprint_B.Area());
  EXPECT_EQ(same.height_m, cube.height_m);
}

}  // namespace
}  // namespace foresight::models
