#include "foresight/sim_hil/ground_truth.hpp"

#include "foresight/sim_hil/suites.hpp"

#include <gtest/gtest.h>

namespace foresight::sim_hil {
namespace {

std::filesystem::path Scene(const char* suite, const char* name) {
  for (const auto& f : SuiteFiles(suite)) {
    if (f.filename() == name) return f;
  }
  return {};
}

TEST(ObservePlanar, MatchesTheWorldsPoses) {
  const ReferenceWorld world(LoadScenario(Scene("vft-hard", "test01.txt")));
  const models::PlanarWorld obs = ObservePlanar(world);
  ASSERT_EQ(obs.state.num_objects, world.num_objects());
  EXPECT_EQ(obs.scene.target, 0);
  for (int i = 0; i < world.num_objects(); ++i) {
    EXPECT_DOUBLE_EQ(obs.state.pose(i).x_m, world.Pose(i).p_W.x());
    EXPECT_DOUBLE_EQ(obs.state.pose(i).yaw_rad, world.Pose(i).yaw_rad);
    EXPECT_EQ(obs.scene.objects[static_cast<std::size_t>(i)].resting_on, -1);
  }
}

TEST(ObservePlanar, CylinderInTheTargetsNotchRestsOnIt) {
  // testo09: a cylinder lies in the cradle of the (rolled) concave target.
  const ReferenceWorld world(LoadScenario(Scene("vft-simple", "testo09.txt")));
  const models::PlanarWorld obs = ObservePlanar(world);
  EXPECT_EQ(obs.scene.objects[3].resting_on, 0);
  EXPECT_TRUE(obs.scene.objects[3].tilted);
  EXPECT_TRUE(obs.scene.objects[0].tilted);
  EXPECT_EQ(obs.scene.objects[1].resting_on, -1);
}

TEST(PlanarFromScenario, FootprintsOfPackedScenesBarelyOverlap) {
  for (const auto& f : SuiteFiles("vft-hard")) {
    const models::PlanarWorld obs = PlanarFromScenario(LoadScenario(f));
    for (int i = 0; i < obs.state.num_objects; ++i) {
      for (int j = i + 1; j < obs.state.num_objects; ++j) {
        EXPECT_LT(models::FootprintOverlapDepth(models::WorldFootprint(obs.scene, obs.state, i),
                                                models::WorldFootprint(obs.scene, obs.state, j)),
                  0.0015)
            << f << " objects " << i << ", " << j;
      }
    }
  }
}

}  // namespace
}  // namespace foresight::sim_hil
