#include "foresight/sim_hil/dense_generator.hpp"

#include "foresight/sim_hil/reference_world.hpp"
#include "foresight/sim_hil/suites.hpp"

#include <gtest/gtest.h>

#include <set>

namespace foresight::sim_hil {
namespace {

models::Footprint At(const SceneObject& o) {
  return models::GetShape(o.shape).cross_section_B.Transformed({o.p_W.x(), o.p_W.y(), o.rpy_rad.z()});
}

TEST(GenerateDensePack, PacksAreTightValidAndEncloseTheTarget) {
  const models::Workspace ws;
  std::set<DenseLayout> layouts;
  std::set<models::ShapeClass> shapes;
  for (std::uint64_t seed : {0ull, 1ull, 2ull, 3ull, 4ull, 5ull, 10000ull, 10001ull, 10002ull}) {
    const Scenario s = GenerateDensePack(seed);
    layouts.insert(DenseLayoutOf(seed));
    ASSERT_GE(s.objects.size(), 12u) << seed;
    ASSERT_LE(s.objects.size(), 25u) << seed;
    EXPECT_LT((s.objects[0].rgb - kTargetRgb).norm(), 1e-12);
    EXPECT_EQ(EnclosedSides(s, 0.002), 4) << seed;
    for (std::size_t i = 0; i < s.objects.size(); ++i) {
      shapes.insert(s.objects[i].shape);
      const models::Footprint f = At(s.objects[i]);
      for (const models::ConvexPolygon& part : f.parts()) {
        for (const models::Vec2& v : part.vertices()) EXPECT_TRUE(ws.Contains(v)) << seed << " object " << i;
      }
      for (std::size_t j = 0; j < i; ++j)
        EXPECT_LT(models::FootprintOverlapDepth(f, At(s.objects[j])), 0.0) << seed << " " << i << "/" << j;
    }
  }
  EXPECT_EQ(layouts.size(), 3u);
  EXPECT_GE(shapes.size(), 6u);
}

TEST(GenerateDensePack, TheSameSeedGivesTheSameSceneAndFormatsRoundTrip) {
  const Scenario a = GenerateDensePack(7), b = GenerateDensePack(7), c = GenerateDensePack(8);
  EXPECT_EQ(a.source, "dense-000007");
  EXPECT_EQ(FormatScenario(a), FormatScenario(b));
  EXPECT_NE(FormatScenario(a), FormatScenario(c));
  EXPECT_EQ(FormatScenario(ParseScenario(FormatScenario(a), "again")), FormatScenario(a));
}

TEST(GenerateDensePack, NeighboursStayAgainstTheTargetAfterSettling) {
  for (std::uint64_t seed : {0ull, 1ull, 2ull}) {
    const Scenario s = GenerateDensePack(seed);
    const ReferenceWorld world(s, {}, Perturbation{seed});
    Scenario settled = s;
    for (int i = 0; i < world.num_objects(); ++i) {
      settled.objects[static_cast<std::size_t>(i)].p_W = world.Pose(i).p_W;
      settled.objects[static_cast<std::size_t>(i)].rpy_rad.z() = world.Pose(i).yaw_rad;
    }
    EXPECT_GE(EnclosedSides(settled, 0.003), 3) << seed;
  }
}

TEST(EnclosedSides, CountsTheSidesWithANeighbourClose) {
  Scenario s;
  auto add = [&](double x, double y) {
    SceneObject o;
    o.shape = models::ShapeClass::kCube;
    o.p_W = {x, y, 0.0225};
    s.objects.push_back(o);
  };
  add(0.5, 0.0);
  add(0.5461, 0.0);   // +x, 1.1 mm away
  add(0.5, -0.0465);  // -y, 1.5 mm away
  add(0.5, 0.06);     // +y, 15 mm away: not enclosing
  EXPECT_EQ(EnclosedSides(s, 0.002), 2);
  EXPECT_EQ(EnclosedSides(s, 0.001), 0);
}

TEST(Suites, GeneratedSuitesRolesAndDefaultMargins) {
  EXPECT_EQ(GeneratedSuiteSeeds("dense-dev").front(), 0u);
  EXPECT_LT(GeneratedSuiteSeeds("dense-dev").back(), 10000u);
  EXPECT_GE(GeneratedSuiteSeeds("dense-report").front(), 10000u);
  EXPECT_TRUE(GeneratedSuiteSeeds("vft-hard").empty());
  const std::vector<Scenario> dev = LoadSuite("dense-dev");
  EXPECT_EQ(dev.size(), GeneratedSuiteSeeds("dense-dev").size());
  EXPECT_EQ(dev[3].source, "dense-000003");
  EXPECT_EQ(LoadSuite("vft-simple").size(), 10u);
  EXPECT_EQ(RoleOf("vft-hard"), SuiteRole::kReport);
  EXPECT_EQ(RoleOf("dense-report"), SuiteRole::kReport);
  EXPECT_EQ(RoleOf("pmbs-random-hard"), SuiteRole::kDevelopment);
  EXPECT_EQ(RoleOf("dense-dev"), SuiteRole::kDevelopment);
  EXPECT_EQ(RoleOf("/some/folder"), SuiteRole::kOther);
  EXPECT_EQ(DefaultCollisionMargin_m("vft-hard"), 0.001);
  EXPECT_EQ(DefaultCollisionMargin_m("vft-simple"), 0.001);
  EXPECT_EQ(DefaultCollisionMargin_m("pmbs-random-hard"), 0.0);
  EXPECT_EQ(DefaultCollisionMargin_m("dense-report"), 0.0);
  EXPECT_EQ(DefaultCollisionMarginForFile_m(SuiteFiles("vft-hard")[4]), 0.001);
  EXPECT_EQ(DefaultCollisionMarginForFile_m(SuiteFiles("pmbs-random-hard")[4]), 0.0);
  try {
    SuiteFiles("dense-dev");
    FAIL();
  } catch (const std::runtime_error& e) {
    EXPECT_STREQ(e.what(), "suite 'dense-dev': a generated suite, it has no files");
  }
}

}  // namespace
}  // namespace foresight::sim_hil
