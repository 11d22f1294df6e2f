#include "foresight/models/grasp_evaluator.hpp"

#include "alloc_counter.hpp"
#include "planar_worlds.hpp"

#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <cmath>

namespace foresight::models {
namespace {

using foresight::testing::MakeWorld;

// A 45 mm cube with cubes 2 mm away on all four sides.
PlanarWorld BoxedIn() {
  return MakeWorld({{ShapeClass::kCube, 0.5, 0.0, 0.0},
                    {ShapeClass::kCube, 0.547, 0.0, 0.0},
                    {ShapeClass::kCube, 0.453, 0.0, 0.0},
                    {ShapeClass::kCube, 0.5, 0.047, 0.0},
                    {ShapeClass::kCube, 0.5, -0.047, 0.0}});
}

TEST(GraspEvaluator, FreeTargetIsSure) {
  const PlanarWorld w = MakeWorld({{ShapeClass::kCube, 0.5, 0.0, 0.3}, {ShapeClass::kRect, 0.4, 0.15, 0.0}});
  const Grasp g = GraspEvaluator().Evaluate(w.scene, w.state);
  EXPECT_DOUBLE_EQ(g.score, 1.0);
  EXPECT_NEAR(g.width_m, 0.045, 1e-9);
  EXPECT_NEAR(g.pose_W.x_m, 0.5, 1e-9);
}

TEST(GraspEvaluator, BoxedInOnAllSidesIsImpossible) {
  const PlanarWorld w = BoxedIn();
  EXPECT_EQ(GraspEvaluator().Evaluate(w.scene, w.state).score, 0.0);
}

TEST(GraspEvaluator, NeighboursOnOneAxisLeaveTheOther) {
  // Blocked along x, free along y: the best grasp closes along y.
  const PlanarWorld w = MakeWorld(
      {{ShapeClass::kCube, 0.5, 0.0, 0.0}, {ShapeClass::kCube, 0.546, 0.0, 0.0}, {ShapeClass::kCube, 0.454, 0.0, 0.0}});
  const Grasp g = GraspEvaluator().Evaluate(w.scene, w.state);
  EXPECT_DOUBLE_EQ(g.score, 1.0);
  EXPECT_NEAR(std::abs(std::sin(g.pose_W.yaw_rad)), 1.0, 1e-9);
  // Closing along x is blocked.
  EXPECT_EQ(GraspEvaluator().BestForYaw(w.scene, w.state, 0.0).score, 0.0);
}

TEST(GraspEvaluator, ScoreGrowsWithClearance) {
  // Closing along x, a neighbour just beyond the pre-shaped open pad on the +x side (one opening
  // only, so the clearance is measured from that pad).
  GraspConfig config;
  config.min_open_margin_m = config.open_margin_m;
  auto score_with_gap = [&](double gap) {
    const double half_open = 0.0225 + config.open_margin_m;     // half a cube + the margin
    const double x = 0.5 + half_open + 0.00635 + gap + 0.0225;  // pad outer face + gap + half a cube
    const PlanarWorld w = MakeWorld({{ShapeClass::kCube, 0.5, 0.0, 0.0}, {ShapeClass::kCube, x, 0.0, 0.0}});
    return GraspEvaluator(config).BestForYaw(w.scene, w.state, 0.0).score;
  };
  const double sure = config.sure_clearance_m;
  EXPECT_EQ(score_with_gap(-0.001), 0.0);
  EXPECT_GT(score_with_gap(0.3 * sure), 0.0);
  EXPECT_LT(score_with_gap(0.3 * sure), score_with_gap(0.8 * sure));
  EXPECT_LT(score_with_gap(0.8 * sure), 1.0);
  EXPECT_DOUBLE_EQ(score_with_gap(1.5 * sure), 1.0);
}

TEST(GraspEvaluator, PrefersPadsFlatOnFacesToARoomierDiagonalWhenAsked) {
  // A cube with a half cube (its long side along the axis) beside each face, twice the sure
  // clearance beyond the narrow pads: both square axes are sure, and the diagonals, whose pads
  // pass beside the half cubes, are sure with more room. With prefer_pads_flat the square axis
  // wins; by default the roomier diagonal does.
  GraspConfig flat_first;
  flat_first.prefer_pads_flat = true;
  const GraspEvaluator evaluator(flat_first);
  const GraspConfig& c = evaluator.config();
  const double d = 0.0225 + c.min_open_margin_m + c.pad_thickness_m + 2.0 * c.sure_clearance_m + 0.0225;
  const PlanarWorld w = MakeWorld({{ShapeClass::kCube, 0.5, 0.0, 0.0},
                                   {ShapeClass::kHalfCube, 0.5 + d, 0.0, kPi / 2},
                                   {ShapeClass::kHalfCube, 0.5 - d, 0.0, kPi / 2},
                                   {ShapeClass::kHalfCube, 0.5, d, 0.0},
                                   {ShapeClass::kHalfCube, 0.5, -d, 0.0}});
  const Grasp diagonal = evaluator.BestForYaw(w.scene, w.state, kPi / 4);
  const Grasp square = evaluator.BestForYaw(w.scene, w.state, 0.0);
  ASSERT_DOUBLE_EQ(diagonal.score, 1.0);
  ASSERT_DOUBLE_EQ(square.score, 1.0);
  EXPECT_FALSE(diagonal.pads_flat);
  EXPECT_TRUE(square.pads_flat);
  EXPECT_GT(diagonal.clearance_m, square.clearance_m + 0.002);
  const Grasp best = evaluator.Evaluate(w.scene, w.state);
  EXPECT_DOUBLE_EQ(best.score, 1.0);
  EXPECT_TRUE(best.pads_flat);
  EXPECT_NEAR(std::sin(2.0 * best.pose_W.yaw_rad), 0.0, 1e-9);
  const Grasp roomiest = GraspEvaluator().Evaluate(w.scene, w.state);
  EXPECT_DOUBLE_EQ(roomiest.score, 1.0);
  EXPECT_FALSE(roomiest.pads_flat);
  EXPECT_DOUBLE_EQ(roomiest.clearance_m, diagonal.clearance_m);
}

TEST(GraspEvaluator, FingersOpenOnlyToTheTargetWidthPlusTheMargin) {
  // Neighbours `gap` from the 45 mm cube on both sides along x: inside the full 85 mm stroke's
  // pads, beyond pads opened to 45 mm plus the margin on each side.
  auto grasp_with_gap = [](double gap, const GraspConfig& config) {
    const double x = 0.0225 + gap + 0.0225;
    const PlanarWorld w = MakeWorld({{ShapeClass::kCube, 0.5, 0.0, 0.0},
                                     {ShapeClass::kCube, 0.5 + x, 0.0, 0.0},
                                     {ShapeClass::kCube, 0.5 - x, 0.0, 0.0}});
    return GraspEvaluator(config).BestForYaw(w.scene, w.state, 0.0);
  };
  const GraspConfig config;
  // 25 mm: the wide pre-shape (10 mm a side) leaves 8.65 mm to the neighbours: sure.
  const Grasp wide = grasp_with_gap(0.025, config);
  EXPECT_DOUBLE_EQ(wide.score, 1.0);
  EXPECT_NEAR(wide.opening_m, 0.045 + 2.0 * config.open_margin_m, 1e-9);
  EXPECT_NEAR(wide.clearance_m, 0.025 - config.open_margin_m - 0.00635, 1e-9);
  // 15 mm: only the narrow one (5 mm a side) clears them, by 3.65 mm.
  const Grasp narrow = grasp_with_gap(0.015, config);
  EXPECT_GT(narrow.score, 0.0);
  EXPECT_NEAR(narrow.opening_m, 0.045 + 2.0 * config.min_open_margin_m, 1e-9);
  EXPECT_NEAR(narrow.clearance_m, 0.015 - config.min_open_margin_m - 0.00635, 1e-9);
  // 19.5 mm: the wide one leaves 3.15 mm, sure but under narrow_below_clearance_m (4 mm), so the
  // narrow one is taken for its 8.15 mm; with the threshold at 3 mm the wide one stays.
  const Grasp roomier = grasp_with_gap(0.0195, config);
  EXPECT_DOUBLE_EQ(roomier.score, 1.0);
  EXPECT_NEAR(roomier.clearance_m, 0.0195 - config.min_open_margin_m - 0.00635, 1e-9);
  GraspConfig wide_first = config;
  wide_first.narrow_below_clearance_m = 0.003;
  EXPECT_NEAR(grasp_with_gap(0.0195, wide_first).opening_m, 0.045 + 2.0 * config.open_margin_m, 1e-9);
  // Fingers opened to the whole stroke land on the neighbours at either gap.
  GraspConfig full;
  full.open_margin_m = full.min_open_margin_m = 1.0;
  for (double gap : {0.015, 0.025}) {
    const Grasp g = grasp_with_gap(gap, full);
    EXPECT_EQ(g.score, 0.0) << gap;
    EXPECT_LT(g.clearance_m, 0.0) << gap;
    EXPECT_NEAR(g.opening_m, 0.085, 1e-9) << gap;
  }
}

TEST(GraspEvaluator, AGraspRuledOutStillCarriesAnExecutableOpening) {
  // Boxed in on all sides: nothing scores, but a planner that grasps anyway (grasp-only, or a
  // fallback) must hand the gripper an opening it accepts, not zero.
  const PlanarWorld w = BoxedIn();
  const Grasp g = GraspEvaluator().Evaluate(w.scene, w.state);
  EXPECT_EQ(g.score, 0.0);
  EXPECT_GT(g.opening_m, 0.0);
  EXPECT_LE(g.opening_m, GraspConfig{}.max_opening_m);
  PlanarWorld gone = w;
  gone.state.flags[0] |= kRemoved;
  EXPECT_DOUBLE_EQ(GraspEvaluator().Evaluate(gone.scene, gone.state).opening_m, GraspConfig{}.max_opening_m);
}

TEST(GraspEvaluator, TooWideForTheStrokeIsImpossible) {
  PlanarWorld w;
  w.scene.objects.push_back(MakeUnknownObjectModel(Footprint(ConvexPolygon::Box(Vec2::Zero(), 0.05, 0.05)), 0.045));
  w.state.pose(w.state.num_objects++) = {0.5, 0.0, 0.0};
  EXPECT_EQ(GraspEvaluator().Evaluate(w.scene, w.state).score, 0.0);
}

// Measured in the reference world: a lone triangle is lifted only when the closing axis is
// within about 11 degrees of square to its base; a cube at any axis (it turns flat on the pads).
TEST(GraspEvaluator, TriangleHoldsOnlySquareToItsBase) {
  const double yaw = 0.4, deg = kPi / 180.0;
  const PlanarWorld w = MakeWorld({{ShapeClass::kTriangle, 0.5, 0.0, yaw}});
  const GraspEvaluator grasps;
  const Grasp best = grasps.Evaluate(w.scene, w.state);
  EXPECT_DOUBLE_EQ(best.score, 1.0);
  EXPECT_NEAR(std::remainder(best.pose_W.yaw_rad - yaw, kPi), 0.0, 1e-9);
  EXPECT_DOUBLE_EQ(grasps.BestForYaw(w.scene, w.state, yaw + 11.25 * deg).score, 1.0);
  EXPECT_EQ(grasps.BestForYaw(w.scene, w.state, yaw + 22.5 * deg).score, 0.0);
  EXPECT_EQ(grasps.BestForYaw(w.scene, w.state, yaw + 135.0 * deg).score, 0.0);  // square to a slanted face
  EXPECT_EQ(grasps.BestForYaw(w.scene, w.state, yaw - 45.0 * deg).score, 0.0);
  // Base and apex 6 mm off the centroid swing out on the lift.
  const Vec2 across(-std::sin(yaw), std::cos(yaw));
  for (double d : {-0.006, 0.006}) {
    const Vec2 c = best.pose_W.Translation() + d * across;
    EXPECT_EQ(grasps.Score(w.scene, w.state, {c.x(), c.y(), best.pose_W.yaw_rad}).score, 0.0) << d;
  }
}

// Measured in the reference world: across its 22 mm thickness a lone half cylinder is lifted with
// the pads centred on its arc, not 6 mm off it.
// A body tilted by a fraction of a degree has an outline whose corners are split in two; the
// triangle's 45-degree corners must still count as sharp.
TEST(GraspEvaluator, SlightlyTiltedTriangleStillHoldsOnlySquareToItsBase) {
  PlanarWorld w;
  const Eigen::Matrix3d tilt = Eigen::AngleAxisd(0.01, Eigen::Vector3d(1.0, 1.0, 0.0).normalized()).toRotationMatrix();
  w.scene.objects.push_back(MakeObjectModel(ShapeClass::kTriangle, tilt, nullptr));
  w.state.pose(w.state.num_objects++) = {0.5, 0.0, 0.0};
  ASSERT_GT(w.scene.objects[0].footprint_B.parts()[0].size(), 3);
  const GraspEvaluator grasps;
  EXPECT_DOUBLE_EQ(grasps.BestForYaw(w.scene, w.state, 0.0).score, 1.0);
  EXPECT_EQ(grasps.BestForYaw(w.scene, w.state, 22.5 * kPi / 180.0).score, 0.0);
  EXPECT_EQ(grasps.BestForYaw(w.scene, w.state, -22.5 * kPi / 180.0).score, 0.0);
}

TEST(GraspEvaluator, HalfCylinderIsPressedOnTheCentreOfItsArc) {
  const PlanarWorld w = MakeWorld({{ShapeClass::kHalfCylinder, 0.5, 0.0, 0.0}});
  const GraspEvaluator grasps;
  const double across = kPi / 2.0;  // the closing axis square to the flat face
  const Grasp centred = grasps.BestForYaw(w.scene, w.state, across);
  EXPECT_DOUBLE_EQ(centred.score, 1.0);
  EXPECT_NEAR(centred.pose_W.x_m, 0.5, 1e-9);
  for (double dx : {-0.006, 0.006}) {
    EXPECT_EQ(grasps.Score(w.scene, w.state, {0.5 + dx, centred.pose_W.y_m, across}).score, 0.0) << dx;
  }
  // Along the flat face the pads meet the two corners where face and arc join: it squirts out.
  EXPECT_EQ(grasps.BestForYaw(w.scene, w.state, 0.0).score, 0.0);
}

TEST(GraspEvaluator, BoxesHoldAtEveryAxis) {
  const PlanarWorld w = MakeWorld({{ShapeClass::kCube, 0.5, 0.0, 0.0}});
  const GraspEvaluator grasps;
  for (double deg : {0.0, 22.5, 45.0, 67.5}) {
    const Grasp g = grasps.BestForYaw(w.scene, w.state, deg * kPi / 180.0);
    EXPECT_DOUBLE_EQ(g.score, 1.0) << deg;
    const Vec2 b(-std::sin(g.pose_W.yaw_rad), std::cos(g.pose_W.yaw_rad));
    const Vec2 off = g.pose_W.Translation() + 0.006 * b;
    EXPECT_DOUBLE_EQ(grasps.Score(w.scene, w.state, {off.x(), off.y(), g.pose_W.yaw_rad}).score, 1.0) << deg;
  }
}

TEST(GraspEvaluator, RemovedTargetScoresZero) {
  PlanarWorld w = MakeWorld({{ShapeClass::kCube, 0.5, 0.0, 0.0}});
  w.state.flags[0] |= kRemoved;
  EXPECT_EQ(GraspEvaluator().Evaluate(w.scene, w.state).score, 0.0);
}

TEST(GraspEvaluator, EvaluateAllocatesNothing) {
  const PlanarWorld w = MakeWorld({{ShapeClass::kCube, 0.5, 0.0, 0.0}, {ShapeClass::kConcave, 0.5, 0.07, 0.0}});
  const GraspEvaluator eval;
  eval.Evaluate(w.scene, w.state);
  const testing::AllocationGuard guard;
  for (int k = 0; k < 10; ++k) eval.Evaluate(w.scene, w.state);
  EXPECT_EQ(guard.count(), 0u);
}

}  // namespace
}  // namespace foresight::models
