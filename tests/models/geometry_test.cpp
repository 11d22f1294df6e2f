#include "foresight/models/geometry.hpp"

#include <gtest/gtest.h>

namespace foresight::models {
namespace {

TEST(WrapAngle, MapsIntoHalfOpenInterval) {
  EXPECT_NEAR(WrapAngle(3.0 * kPi), kPi, 1e-12);
  EXPECT_NEAR(WrapAngle(-kPi), kPi, 1e-12);
  EXPECT_NEAR(WrapAngle(0.25), 0.25, 1e-15);
  EXPECT_NEAR(WrapAngle(-2.0 * kPi - 0.25), -0.25, 1e-12);
}

TEST(SymmetricAngleDistance, RespectsSymmetryOrder) {
  EXPECT_NEAR(SymmetricAngleDistance(0.0, kPi / 2, 4), 0.0, 1e-12);      // square
  EXPECT_NEAR(SymmetricAngleDistance(0.0, kPi / 2, 2), kPi / 2, 1e-12);  // rectangle
  EXPECT_NEAR(SymmetricAngleDistance(0.1, kPi + 0.1, 2), 0.0, 1e-12);
  EXPECT_NEAR(SymmetricAngleDistance(0.0, 1.0, 0), 0.0, 0.0);  // cylinder
  EXPECT_NEAR(SymmetricAngleDistance(0.2, -0.2, 1), 0.4, 1e-12);
}

TEST(Pose2, ComposeAndInverse) {
  const Pose2 X{0.5, -0.1, kPi / 2};
  const Vec2 p_B(0.1, 0.0);
  const Vec2 p_W = X.Apply(p_B);
  EXPECT_NEAR(p_W.x(), 0.5, 1e-12);
  EXPECT_NEAR(p_W.y(), 0.0, 1e-12);
  EXPECT_TRUE(X.InverseApply(p_W).isApprox(p_B, 1e-12));
  const Pose2 Y = X.Compose({0.1, 0.0, kPi / 2});
  EXPECT_NEAR(Y.x_m, 0.5, 1e-12);
  EXPECT_NEAR(Y.y_m, 0.0, 1e-12);
  EXPECT_NEAR(Y.yaw_rad, kPi, 1e-12);
}

TEST(ConvexPolygon, BoxAreaCentroidContains) {
  const ConvexPolygon box = ConvexPolygon::Box(Vec2(1.0, 2.0), 0.5, 0.25);
  EXPECT_DOUBLE_EQ(box.Area(), 0.5);
  EXPECT_TRUE(box.Centroid().isApprox(Vec2(1.0, 2.0)));
  EXPECT_TRUE(box.Contains(Vec2(1.4, 2.2)));
  EXPECT_FALSE(box.Contains(Vec2(1.6, 2.0)));
  EXPECT_DOUBLE_EQ(box.Support(Vec2::UnitX()), 1.5);
}

TEST(ConvexPolygon, HullDropsInteriorAndCollinearPoints) {
  const std::array<Vec2, 7> pts = {Vec2(0, 0), Vec2(1, 0),     Vec2(0.5, 0),  Vec2(1, 1),
                                   Vec2(0, 1), Vec2(0.5, 0.5), Vec2(0.2, 0.7)};
  const ConvexPolygon hull = ConvexPolygon::Hull(pts);
  EXPECT_EQ(hull.size(), 4);
  EXPECT_DOUBLE_EQ(hull.Area(), 1.0);  // counter-clockwise: positive area
}

TEST(ConvexPolygon, HullOfTooManyPointsStaysWithinCapacity) {
  std::array<Vec2, 64> pts{};
  for (int i = 0; i < 64; ++i) pts[static_cast<std::size_t>(i)] = Vec2(std::cos(i * kPi / 32), std::sin(i * kPi / 32));
  const ConvexPolygon hull = ConvexPolygon::Hull(pts);
  EXPECT_EQ(hull.size(), kMaxPolygonVertices);
  EXPECT_NEAR(hull.Area(), kPi, 0.1);
}

TEST(PolygonOverlap, DepthAndAxis) {
  const ConvexPolygon a = ConvexPolygon::Box(Vec2(0, 0), 1, 1);
  const ConvexPolygon b = ConvexPolygon::Box(Vec2(1.8, 0.1), 1, 1);
  const Overlap o = PolygonOverlap(a, b);
  EXPECT_NEAR(o.depth_m, 0.2, 1e-12);
  EXPECT_TRUE(o.axis_ab.isApprox(Vec2::UnitX()));
  const ConvexPolygon c = ConvexPolygon::Box(Vec2(0, 2.5), 1, 1);
  EXPECT_NEAR(PolygonOverlap(a, c).depth_m, -0.5, 1e-12);
}

TEST(Footprint, UnionOfPartsTransforms) {
  Footprint f;
  f.AddPart(ConvexPolygon::Box(Vec2(-1, 0), 0.5, 0.5));
  f.AddPart(ConvexPolygon::Box(Vec2(1, 0), 0.5, 0.5));
  EXPECT_DOUBLE_EQ(f.Area(), 2.0);
  EXPECT_FALSE(f.Contains(Vec2(0, 0)));
  const Footprint g = f.Transformed({10.0, 0.0, kPi / 2});
  EXPECT_TRUE(g.Contains(Vec2(10.0, 1.0)));
  EXPECT_FALSE(g.Contains(Vec2(11.0, 0.0)));
  EXPECT_NEAR(f.BoundingRadius(), std::sqrt(1.5 * 1.5 + 0.25), 1e-12);
}

TEST(ConvexPolygon, OffsetMovesEveryEdgeAlongItsNormal) {
  const ConvexPolygon box = ConvexPolygon::Box(Vec2(0.5, 0.0), 0.0225, 0.045);
  const ConvexPolygon grown = box.Offset(0.001);
  for (const Vec2& dir : {Vec2(1, 0), Vec2(-1, 0), Vec2(0, 1), Vec2(0, -1)}) {
    EXPECT_NEAR(grown.Support(dir) - box.Support(dir), 0.001, 1e-12) << dir.transpose();
  }
  EXPECT_NEAR(grown.Area(), 0.047 * 0.092, 1e-12);
  // A triangle's corners move further out than its edges, so that each edge moves by d.
  const std::array<Vec2, 3> tri = {Vec2(0.0225, -0.045), Vec2(0.0225, 0.045), Vec2(-0.0225, 0.0)};
  const ConvexPolygon t = ConvexPolygon::FromVertices(tri), t2 = t.Offset(0.001);
  for (int i = 0; i < 3; ++i) {
    const Vec2 e = (t[(i + 1) % 3] - t[i]).normalized(), n(e.y(), -e.x());
    EXPECT_NEAR(t2.Support(n) - t.Support(n), 0.001, 1e-12) << "edge " << i;
  }
  // Inward and back again is the identity.
  const ConvexPolygon back = t2.Offset(-0.001);
  for (int i = 0; i < 3; ++i) EXPECT_NEAR((back[i] - t[i]).norm(), 0.0, 1e-12);
}

TEST(Footprint, OffsetGrowsEveryPart) {
  Footprint f;
  f.AddPart(ConvexPolygon::Box(Vec2(-1, 0), 0.5, 0.5));
  f.AddPart(ConvexPolygon::Box(Vec2(1, 0), 0.5, 0.5));
  const Footprint g = f.Offset(0.1);
  ASSERT_EQ(g.num_parts(), 2);
  EXPECT_NEAR(g.part(0).Area(), 1.2 * 1.2, 1e-12);
  EXPECT_TRUE(g.Contains(Vec2(1.55, 0.55)));
  EXPECT_FALSE(f.Contains(Vec2(1.55, 0.55)));
}

}  // namespace
}  // namespace foresight::models
