#include "foresight/rt/safety.hpp"

#include <gtest/gtest.h>

namespace foresight::rt {
namespace {

// Square blocks (side `size_m`, height `height_m`) at the given centres; the first is the target.
struct Block {
  double x, y, size_m, height_m;
};

models::PlanarWorld World(std::initializer_list<Block> blocks) {
  models::PlanarWorld w;
  for (const Block& b : blocks) {
    w.scene.objects.push_back(models::MakeUnknownObjectModel(
        models::Footprint(models::ConvexPolygon::Box({0, 0}, 0.5 * b.size_m, 0.5 * b.size_m)), b.height_m));
    w.state.pose(w.state.num_objects++) = {b.x, b.y, 0.0};
  }
  return w;
}

models::Push Push(double x, double y, double direction_rad, double length_m) {
  models::Push p;
  p.start_W = {x, y};
  p.direction_rad = direction_rad;
  p.length_m = length_m;
  p.height_m = 0.01;
  return p;
}

TEST(SafetyChecker, APushIntoBlocksOfTheUsualHeightIsSafe) {
  // The pads push the 45 mm blocks; the fingers pass above them.
  const models::PlanarWorld w = World({{0.50, 0.0, 0.045, 0.046}, {0.55, 0.0, 0.045, 0.046}});
  EXPECT_TRUE(SafetyChecker().CheckPush(w, Push(0.44, 0.0, 0.0, 0.10), 0.15).safe);
}

TEST(SafetyChecker, APushWhoseSweepWouldHitATallObjectIsRefusedNamingIt) {
  const models::PlanarWorld w = World({{0.40, 0.20, 0.045, 0.046}, {0.50, 0.0, 0.045, 0.046}, {0.56, 0.0, 0.05, 0.20}});
  const SafetyVerdict v = SafetyChecker().CheckPush(w, Push(0.44, 0.0, 0.0, 0.10), 0.15);
  ASSERT_FALSE(v.safe);
  EXPECT_EQ(v.object, 2);
  EXPECT_EQ(v.segment, "push line");
  EXPECT_EQ(v.part, "body");  // 90 mm along the push, it reaches the tall object first
  EXPECT_EQ(v.Describe(), "push line: the body would hit object 2 (0.200 m tall)");
  // The same push stopping short of it is safe.
  EXPECT_TRUE(SafetyChecker().CheckPush(w, Push(0.44, 0.0, 0.0, 0.04), 0.15).safe);
}

TEST(SafetyChecker, DescentsLandOnNothing) {
  const models::PlanarWorld w = World({{0.50, 0.0, 0.045, 0.046}, {0.60, 0.0, 0.045, 0.046}});
  // Closed pads coming down onto a block.
  const SafetyVerdict push = SafetyChecker().CheckPush(w, Push(0.51, 0.0, 0.0, 0.05), 0.15);
  ASSERT_FALSE(push.safe);
  EXPECT_EQ(push.segment, "push descent");
  EXPECT_EQ(push.object, 0);
  // A grasp of the target opened to 65 mm clears it; opened to 40 mm its pads would land on it;
  // across the pair the open pads would land on the neighbour.
  models::Grasp g;
  g.pose_W = {0.50, 0.0, 0.0};
  g.opening_m = 0.065;
  EXPECT_TRUE(SafetyChecker().CheckGrasp(w, g, 0.15, 0.005).safe);
  g.opening_m = 0.030;
  EXPECT_EQ(SafetyChecker().CheckGrasp(w, g, 0.15, 0.005).object, 0);
  g.opening_m = 0.085;
  g.pose_W = {0.55, 0.0, 0.0};  // between the two: each pad over one block
  const SafetyVerdict grasp = SafetyChecker().CheckGrasp(w, g, 0.15, 0.005);
  ASSERT_FALSE(grasp.safe);
  EXPECT_EQ(grasp.segment, "grasp descent");
  EXPECT_EQ(grasp.part, "pads");
}

}  // namespace
}  // namespace foresight::rt
