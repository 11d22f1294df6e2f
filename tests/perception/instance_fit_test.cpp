#include "foresight/perception/instance_fit.hpp"

#include <gtest/gtest.h>

#include <vector>

#include "foresight/perception/pipeline.hpp"
#include "frames.hpp"

namespace foresight::perception {
namespace {

using models::ShapeClass;

// Perceives one frame and returns the fit of its largest instance.
InstanceEstimate FitLargest(const std::vector<sim_hil::RenderBody>& bodies, bool noise, std::uint64_t seed = 1) {
  const PerceptionPipeline pipeline;
  PerceptionContext context = pipeline.AllocateContext();
  Observation obs = pipeline.AllocateObservation();
  pipeline.Perceive(test::Input(test::Render(bodies, noise, seed)), {}, &context, &obs);
  EXPECT_EQ(obs.num_objects, static_cast<int>(bodies.size()));
  return obs.num_objects > 0 ? obs.objects[0].fit : InstanceEstimate{};
}

TEST(InstanceFitStage, RecoversEachPublishedBlockAtItsPose) {
  // Every library shape, away from the camera axis, at a yaw that is not a multiple of 15 deg.
  for (const models::ShapeDef& def : models::BuiltinShapes()) {
    const double x = 0.46, y = 0.07, yaw = 0.7;
    const InstanceEstimate est = FitLargest({test::Block(def.shape_class, x, y, yaw, test::kGreen)}, true);
    EXPECT_EQ(est.shape_class, def.shape_class) << def.name;
    EXPECT_NEAR(est.X_WO.x_m, x, 0.002) << def.name;
    EXPECT_NEAR(est.X_WO.y_m, y, 0.002) << def.name;
    EXPECT_LT(models::SymmetricAngleDistance(est.X_WO.yaw_rad, yaw, def.symmetry_order), 2.0 * models::kRadPerDeg)
        << def.name;
    EXPECT_NEAR(est.height_m, def.height_m, 0.003) << def.name;
    EXPECT_GT(est.match_iou, 0.85) << def.name;
    EXPECT_FALSE(est.truncated) << def.name;
  }
}

TEST(InstanceFitStage, RecoversARotatedRectanglesYawModuloItsSymmetry) {
  // 100 deg and -80 deg are the same rectangle; the estimate is reduced to (-90, 90] deg.
  const InstanceEstimate est =
      FitLargest({test::Block(ShapeClass::kRect, 0.55, -0.05, 100.0 * models::kRadPerDeg, test::kOrange)}, true);
  ASSERT_EQ(est.shape_class, ShapeClass::kRect);
  EXPECT_NEAR(est.X_WO.yaw_rad, -80.0 * models::kRadPerDeg, 1.5 * models::kRadPerDeg);
  // A triangle has no symmetry: its yaw is recovered over the full circle.
  const InstanceEstimate tri = FitLargest({test::Block(ShapeClass::kTriangle, 0.55, -0.05, -2.5, test::kOrange)}, true);
  ASSERT_EQ(tri.shape_class, ShapeClass::kTriangle);
  EXPECT_LT(std::abs(models::WrapAngle(tri.X_WO.yaw_rad + 2.5)), 2.0 * models::kRadPerDeg);
}

TEST(InstanceFitStage, AnUnknownPolygonKeepsAnOutlineCloseToItsOwn) {
  // A regular pentagon, 30 mm to its corners, 35 mm tall: no library shape.
  std::array<models::Vec2, 5> v;
  for (int i = 0; i < 5; ++i) {
    v[static_cast<std::size_t>(i)] =
        0.03 * models::Vec2(std::cos(0.4 * models::kPi * i), std::sin(0.4 * models::kPi * i));
  }
  const models::Footprint pentagon(models::ConvexPolygon::FromVertices(v));
  const models::Pose2 X{0.53, 0.02, 0.3};
  const InstanceEstimate est = FitLargest({test::Prism(pentagon, 0.035, X.x_m, X.y_m, X.yaw_rad, test::kYellow)}, true);
  EXPECT_EQ(est.shape_class, ShapeClass::kUnknown);
  EXPECT_NEAR(est.height_m, 0.035, 0.003);
  EXPECT_GT(test::FootprintIou(est.footprint_O.Transformed(est.X_WO), pentagon.Transformed(X)), 0.92);
}

TEST(InstanceFitStage, AnUnknownConcaveObjectBecomesAUnionOfConvexParts) {
  // An L: a 70 x 20 mm bar with a 20 x 40 mm leg, 30 mm tall.
  models::Footprint l_shape;
  l_shape.AddPart(models::ConvexPolygon::Box({0.0, 0.0}, 0.035, 0.01));
  l_shape.AddPart(models::ConvexPolygon::Box({0.025, 0.03}, 0.01, 0.02));
  const models::Pose2 X{0.45, -0.06, -0.4};
  const InstanceEstimate est = FitLargest({test::Prism(l_shape, 0.03, X.x_m, X.y_m, X.yaw_rad, test::kGreen)}, true);
  EXPECT_EQ(est.shape_class, ShapeClass::kUnknown);
  EXPECT_GE(est.footprint_O.num_parts(), 2);
  const models::Footprint truth = l_shape.Transformed(X);
  EXPECT_GT(test::FootprintIou(est.footprint_O.Transformed(est.X_WO), truth), 0.85);
}

TEST(InstanceFitStage, DistanceFieldIsSignedAroundTheOutline) {
  const InstanceFitStage stage({}, {});
  EXPECT_NEAR(stage.ShapeDistance(ShapeClass::kCube, {0.0, 0.0}), -0.0225, 5e-4);
  EXPECT_NEAR(stage.ShapeDistance(ShapeClass::kCube, {0.0225, 0.01}), 0.0, 5e-4);
  EXPECT_NEAR(stage.ShapeDistance(ShapeClass::kCube, {0.05, 0.0}), 0.0275, 5e-4);
  EXPECT_NEAR(stage.ShapeDistance(ShapeClass::kCube, {0.2, 0.0}), 0.1775, 1e-3) << "beyond the field: a bound";
  // The concave block's notch is outside it; the seam between its convex parts is not an edge.
  EXPECT_GT(stage.ShapeDistance(ShapeClass::kConcave, {0.0, 0.015}), 0.0);
  EXPECT_LT(stage.ShapeDistance(ShapeClass::kConcave, {0.0175, -0.015}), -0.005);
}

TEST(InstanceFitStage, RejectsABadMatchThreshold) {
  InstanceFitConfig c;
  c.match_min_iou = 1.5;
  try {
    [[maybe_unused]] const InstanceFitStage stage({}, c);
    FAIL();
  } catch (const std::invalid_argument& e) {
    EXPECT_STREQ(e.what(), "perception config: fit.match_min_iou is 1.5, expected in (0, 1]");
  }
}

}  // namespace
}  // namespace foresight::perception
