#include "foresight/models/push_model.hpp"

#include "alloc_counter.hpp"
#include "planar_worlds.hpp"

#include <gtest/gtest.h>

namespace foresight::models {
namespace {

using foresight::testing::MakeWorld;

PushParams Params() { return DefaultPushParams(); }

TEST(PushModel, CentralPushTranslatesALoneCube) {
  const PlanarWorld w = MakeWorld({{ShapeClass::kCube, 0.5, 0.0, 0.0}});
  const PushModel model(w.scene, Params());
  PlanarState out;
  const Push push{{0.42, 0.0}, 0.0, 0.1, 0.01};
  const PushOutcome o = model.Predict(w.state, push, &out);
  // The pusher's front face (6.35 mm ahead of its centre) meets the cube's back face.
  const double contact_offset = (0.5 - 0.0225) - (0.42 + 0.00635);
  EXPECT_NEAR(out.pose(0).x_m - 0.5, push.length_m - contact_offset, 0.002);
  EXPECT_NEAR(out.pose(0).y_m, 0.0, 1e-9);
  EXPECT_NEAR(out.pose(0).yaw_rad, 0.0, 1e-9);
  EXPECT_EQ(o.moved_mask, 1u);
  EXPECT_TRUE(o.confident());
}

TEST(PushModel, OffCentrePushRotatesTheRightWay) {
  // Pushing along +x above the centre (+y) turns the cube clockwise, below it anticlockwise.
  const PlanarWorld w = MakeWorld({{ShapeClass::kCube, 0.5, 0.0, 0.0}});
  const PushModel model(w.scene, Params());
  PlanarState above, below;
  model.Predict(w.state, {{0.45, 0.02}, 0.0, 0.06, 0.01}, &above);
  model.Predict(w.state, {{0.45, -0.02}, 0.0, 0.06, 0.01}, &below);
  EXPECT_LT(above.pose(0).yaw_rad, -0.05);
  EXPECT_GT(below.pose(0).yaw_rad, 0.05);
  EXPECT_NEAR(above.pose(0).yaw_rad, -below.pose(0).yaw_rad, 1e-9);
}

TEST(PushModel, UntouchedObjectsNeverMove) {
  const PlanarWorld w = MakeWorld({{ShapeClass::kCube, 0.5, 0.0, 0.0},
                                   {ShapeClass::kRect, 0.5, 0.12, 0.3},
                                   {ShapeClass::kCylinder, 0.35, -0.1, 0.0},
                                   {ShapeClass::kConcave, 0.65, -0.12, 1.0}});
  const PushModel model(w.scene, Params());
  PlanarState out;
  const PushOutcome o = model.Predict(w.state, {{0.42, 0.0}, 0.0, 0.1, 0.01}, &out);
  for (int i = 1; i < 4; ++i) {
    EXPECT_EQ(out.pose(i).x_m, w.state.pose(i).x_m) << i;
    EXPECT_EQ(out.pose(i).y_m, w.state.pose(i).y_m) << i;
    EXPECT_EQ(out.pose(i).yaw_rad, w.state.pose(i).yaw_rad) << i;
  }
  EXPECT_EQ(o.moved_mask, 1u);
}

TEST(PushModel, WallOfObjectsTransmitsThePushAlongAChain) {
  // Three cubes in a row 1 mm apart: pushing the first moves the last.
  const PlanarWorld w = MakeWorld({{ShapeClass::kCube, 0.45, 0.0, 0.0},
                                   {ShapeClass::kCube, 0.496, 0.0, 0.0},
                                   {ShapeClass::kCube, 0.542, 0.0, 0.0}});
  const PushModel model(w.scene, Params());
  PlanarState out;
  const PushOutcome o = model.Predict(w.state, {{0.40, 0.0}, 0.0, 0.08, 0.01}, &out);
  EXPECT_EQ(o.moved_mask, 0b111u);
  EXPECT_GT(out.pose(2).x_m - w.state.pose(2).x_m, 0.04);
  EXPECT_NEAR(out.pose(2).y_m, 0.0, 0.002);
  EXPECT_GE(o.max_island, 3);
}

TEST(PushModel, FootprintsDoNotOverlapAfterPushes) {
  // A packed cluster pushed from several sides.
  const PlanarWorld w = MakeWorld({{ShapeClass::kCube, 0.5, 0.0, 0.0},
                                   {ShapeClass::kRect, 0.5, 0.069, 0.0},
                                   {ShapeClass::kHalfCube, 0.5365, 0.0, 0.0},
                                   {ShapeClass::kCylinder, 0.4535, 0.0, 0.0},
                                   {ShapeClass::kTriangle, 0.5, -0.047, kPi / 2},
                                   {ShapeClass::kConcave, 0.58, 0.07, 0.0}});
  const PushModel model(w.scene, Params());
  for (int k = 0; k < 16; ++k) {
    const double dir = 2.0 * kPi * k / 16;
    const Vec2 d(std::cos(dir), std::sin(dir));
    const Push push{Vec2(0.5, 0.0) - 0.12 * d, dir, 0.12, 0.01};
    PlanarState out;
    model.Predict(w.state, push, &out);
    for (int i = 0; i < out.num_objects; ++i) {
      for (int j = i + 1; j < out.num_objects; ++j) {
        EXPECT_LT(FootprintOverlapDepth(WorldFootprint(w.scene, out, i), WorldFootprint(w.scene, out, j)), 0.0005)
            << "push " << k << " objects " << i << ", " << j;
      }
    }
  }
}

TEST(PushModel, DensePackPushesLeaveNoOverlap) {
  // A settled 15-object pack (a generated scene of the model benchmark's timing set) and pushes
  // into it that once left two footprints 1.2-1.7 mm deep in each other.
  const PlanarWorld w = MakeWorld({{ShapeClass::kTriangle, 0.505564, -0.013530, -0.539826},
                                   {ShapeClass::kCube, 0.529629, 0.039182, 3.089483},
                                   {ShapeClass::kCylinder, 0.543945, -0.039170, 0.065485},
                                   {ShapeClass::kCube, 0.504451, 0.087979, -1.102575},
                                   {ShapeClass::kCylinder, 0.516401, -0.082674, -2.880984},
                                   {ShapeClass::kTriangle, 0.476129, -0.055021, 3.032905},
                                   {ShapeClass::kRect, 0.604408, 0.049852, -2.154193},
                                   {ShapeClass::kCylinder, 0.546573, 0.106233, 1.525793},
                                   {ShapeClass::kConcave, 0.412098, 0.011232, -0.962256},
                                   {ShapeClass::kCylinder, 0.561633, -0.083172, 1.096463},
                                   {ShapeClass::kHalfCube, 0.396128, -0.036840, 0.352460},
                                   {ShapeClass::kHalfCube, 0.484878, 0.023609, -2.838359},
                                   {ShapeClass::kCube, 0.418665, -0.085604, -2.786902},
                                   {ShapeClass::kCylinder, 0.482161, -0.110859, -0.098310},
                                   {ShapeClass::kHalfCube, 0.589926, -0.037021, 1.726043}});
  const PushModel model(w.scene, Params());
  const Push pushes[] = {{{0.379910, -0.064539}, -0.132091, 0.05, 0.01},
                         {{0.468149, -0.140174}, 1.481298, 0.05, 0.01},
                         {{0.483550, -0.140908}, 1.664278, 0.05, 0.01},
                         {{0.380010, 0.054049}, -0.956227, 0.05, 0.01},
                         {{0.487109, -0.140716}, 1.735039, 0.05, 0.01}};
  for (const Push& push : pushes) {
    PlanarState out;
    model.Predict(w.state, push, &out);
    for (int i = 0; i < out.num_objects; ++i) {
      for (int j = i + 1; j < out.num_objects; ++j) {
        EXPECT_LT(FootprintOverlapDepth(WorldFootprint(w.scene, out, i), WorldFootprint(w.scene, out, j)), 0.0005)
            << "push from " << push.start_W.transpose() << " objects " << i << ", " << j;
      }
    }
  }
}

TEST(PushModel, MirrorSymmetricSceneGivesAMirroredResult) {
  // Mirror about the line y = 0: (x, y, yaw) -> (x, -y, -yaw); cubes are mirror-symmetric.
  const PlanarWorld w = MakeWorld({{ShapeClass::kCube, 0.5, 0.01, 0.2}, {ShapeClass::kCube, 0.55, 0.04, -0.1}});
  const PlanarWorld m = MakeWorld({{ShapeClass::kCube, 0.5, -0.01, -0.2}, {ShapeClass::kCube, 0.55, -0.04, 0.1}});
  const PushModel model_w(w.scene, Params()), model_m(m.scene, Params());
  PlanarState out_w, out_m;
  model_w.Predict(w.state, {{0.43, 0.015}, 0.1, 0.1, 0.01}, &out_w);
  model_m.Predict(m.state, {{0.43, -0.015}, -0.1, 0.1, 0.01}, &out_m);
  // Contacts are visited in a different order in the mirror image; where exact pivoting gives way
  // to Gauss-Seidel (tolerance 1e-4 of the load) the two agree to that precision, not bitwise.
  for (int i = 0; i < 2; ++i) {
    EXPECT_NEAR(out_w.pose(i).x_m, out_m.pose(i).x_m, 1e-4) << i;
    EXPECT_NEAR(out_w.pose(i).y_m, -out_m.pose(i).y_m, 1e-4) << i;
    EXPECT_NEAR(out_w.pose(i).yaw_rad, -out_m.pose(i).yaw_rad, 2e-3) << i;
  }
  EXPECT_GT(std::abs(out_w.pose(1).x_m - w.state.pose(1).x_m), 0.01);  // the chain really moved
}

TEST(PushModel, ObjectsLeavingTheWorkspaceAreFlagged) {
  const PlanarWorld w = MakeWorld({{ShapeClass::kCube, 0.7, 0.0, 0.0}});
  const PushModel model(w.scene, Params());
  PlanarState out;
  const PushOutcome o = model.Predict(w.state, {{0.64, 0.0}, 0.0, 0.12, 0.01}, &out);
  EXPECT_EQ(o.left_mask, 1u);
  EXPECT_TRUE(out.flags[0] & kOutOfWorkspace);
}

TEST(PushModel, ObjectsLowerThanThePushPassUnder) {
  PlanarWorld w;
  w.scene.objects.push_back(MakeUnknownObjectModel(Footprint(ConvexPolygon::Box(Vec2::Zero(), 0.02, 0.02)), 0.008));
  w.state.pose(w.state.num_objects++) = {0.5, 0.0, 0.0};
  const PushModel model(w.scene, Params());
  PlanarState out;
  EXPECT_EQ(model.Predict(w.state, {{0.44, 0.0}, 0.0, 0.1, 0.01}, &out).moved_mask, 0u);
}

TEST(PushModel, PredictAllocatesNothingAfterWarmUp) {
  const PlanarWorld w = MakeWorld({{ShapeClass::kCube, 0.5, 0.0, 0.0},
                                   {ShapeClass::kConcave, 0.5, 0.07, 0.0},
                                   {ShapeClass::kCylinder, 0.548, 0.0, 0.0}});
  const PushModel model(w.scene, Params());
  PlanarState out;
  const Push push{{0.44, 0.01}, 0.2, 0.1, 0.01};
  model.Predict(w.state, push, &out);
  const testing::AllocationGuard guard;
  for (int k = 0; k < 10; ++k) model.Predict(w.state, push, &out);
  EXPECT_EQ(guard.count(), 0u);
}

TEST(CollidePolygons, FaceContactGivesTwoPoints) {
  const ConvexPolygon a = ConvexPolygon::Box(Vec2::Zero(), 0.01, 0.01);
  const ConvexPolygon b = ConvexPolygon::Box(Vec2(0.0195, 0.005), 0.01, 0.01);
  ContactPoint cp[2];
  ASSERT_EQ(CollidePolygons(a, b, 0.001, cp), 2);
  for (const ContactPoint& c : cp) {
    EXPECT_TRUE(c.normal_ab.isApprox(Vec2::UnitX()));
    EXPECT_NEAR(c.separation_m, -0.0005, 1e-12);
  }
  EXPECT_EQ(CollidePolygons(a, ConvexPolygon::Box(Vec2(0.03, 0.0), 0.01, 0.01), 0.001, cp), 0);
}

TEST(SweepDistance, DistanceToFirstContact) {
  const ConvexPolygon a = ConvexPolygon::Box(Vec2::Zero(), 0.01, 0.01);
  const ConvexPolygon b = ConvexPolygon::Box(Vec2(0.05, 0.0), 0.01, 0.01);
  EXPECT_NEAR(SweepDistance(a, Vec2::UnitX(), b), 0.03, 1e-12);
  EXPECT_EQ(SweepDistance(a, -Vec2::UnitX(), b), std::numeric_limits<double>::infinity());
}

}  // namespace
}  // namespace foresight::models
