#include "foresight/anytime_mcts/candidates.hpp"

#include "alloc_counter.hpp"

#include <gtest/gtest.h>

namespace foresight::anytime_mcts {
namespace {

using models::ShapeClass;

models::PlanarWorld Cluster() {
  models::PlanarWorld w;
  const std::array<std::tuple<ShapeClass, double, double>, 4> objects = {{{ShapeClass::kCube, 0.5, 0.0},
                                                                          {ShapeClass::kCube, 0.547, 0.0},
                                                                          {ShapeClass::kRect, 0.5, 0.07},
                                                                          {ShapeClass::kCylinder, 0.45, -0.05}}};
  for (const auto& [shape, x, y] : objects) {
    w.scene.objects.push_back(models::MakeObjectModel(shape, Eigen::Matrix3d::Identity(), nullptr));
    w.state.pose(w.state.num_objects++) = {x, y, 0.0};
  }
  return w;
}

TEST(GenerateCandidates, EveryStartLetsTheGripperDescend) {
  const models::PlanarWorld w = Cluster();
  const models::PushModel model(w.scene, models::DefaultPushParams());
  auto list = std::make_unique<CandidateList>();
  CandidateConfig cfg;
  GenerateCandidates(model, w.state, cfg, nullptr, list.get());
  // 4 principal axes + 12 contour points per object, at each length; some starts are blocked.
  const int lengths =
      static_cast<int>(std::count_if(cfg.lengths_m.begin(), cfg.lengths_m.end(), [](double l) { return l > 0; }));
  EXPECT_GT(list->size, 4 * 8 * lengths);
  EXPECT_LE(list->size, 4 * 16 * lengths);
  for (int c = 0; c < list->size; ++c) {
    const Candidate& cand = list->items[static_cast<std::size_t>(c)];
    const models::ConvexPolygon pusher = model.PusherFootprint(cand.push.start_W, cand.push.direction_rad);
    for (int i = 0; i < w.state.num_objects; ++i) {
      for (const auto& part : w.scene.objects[static_cast<std::size_t>(i)].footprint_B.parts()) {
        EXPECT_LT(models::PolygonOverlap(pusher, part.Transformed(w.state.pose(i))).depth_m, -0.5 * cfg.clearance_m);
      }
    }
    EXPECT_TRUE(w.scene.workspace.Contains(cand.push.start_W));
    // Aimed at its object: the push line passes near the object's centre.
    const models::Vec2 to = w.state.pose(cand.object).Translation() - cand.push.start_W;
    EXPECT_LT(std::abs(to.x() * std::sin(cand.push.direction_rad) - to.y() * std::cos(cand.push.direction_rad)), 0.03);
  }
}

TEST(GenerateCandidates, ContinuationComesFirst) {
  const models::PlanarWorld w = Cluster();
  const models::PushModel model(w.scene, models::DefaultPushParams());
  auto list = std::make_unique<CandidateList>();
  const models::Push previous{{0.40, 0.0}, 0.0, 0.05, 0.01};
  GenerateCandidates(model, w.state, {}, &previous, list.get());
  ASSERT_GT(list->size, 2);
  EXPECT_EQ(list->items[0].kind, 2);
  EXPECT_TRUE(list->items[0].push.start_W.isApprox(previous.End()));
  EXPECT_DOUBLE_EQ(list->items[0].push.direction_rad, 0.0);
}

TEST(GenerateCandidates, AllocatesNothing) {
  const models::PlanarWorld w = Cluster();
  const models::PushModel model(w.scene, models::DefaultPushParams());
  auto list = std::make_unique<CandidateList>();
  GenerateCandidates(model, w.state, {}, nullptr, list.get());
  const testing::AllocationGuard guard;
  GenerateCandidates(model, w.state, {}, nullptr, list.get());
  EXPECT_EQ(guard.count(), 0u);
}

}  // namespace
}  // namespace foresight::anytime_mcts
