// bench soak: episodes through the controller against the simulator over UDP, their memory samples.
#include "foresight/bench/soak.hpp"

#include <gtest/gtest.h>

#include <cstdlib>
#include <vector>

#include "test_files.hpp"

namespace foresight::bench {
namespace {

TEST(SoakFault, DrawIsAFunctionOfSeedAndEpisode) {
  bool side_a = false, side_b = false;
  for (int episode = 0; episode < 50; ++episode) {
    EXPECT_EQ(DrawSoakFault(7, episode, 0.75, &side_a), DrawSoakFault(7, episode, 0.75, &side_b));
    EXPECT_EQ(side_a, side_b);
  }
  EXPECT_EQ(DrawSoakFault(7, 3, 0.0, &side_a), "");  // probability 0: never a fault
}

TEST(SoakMemory, HeapInUseFollowsAnAllocationHeldAndFreed) {
  const std::int64_t before_kib = HeapInUseKib();
  std::vector<char> held(8u << 20, 1);  // 8 MiB, touched
  EXPECT_GE(HeapInUseKib() - before_kib, 8 * 1024 - 64);
  held = {};
  held.shrink_to_fit();
  EXPECT_LT(HeapInUseKib() - before_kib, 1024);
  EXPECT_GT(ResidentKib(), 0);
}

TEST(Soak, RunsEpisodesThroughTheControllerAndSamplesEachOne) {
  SoakOptions o;
  o.episodes = 2;
  o.iterations = 20;
  o.sample_every = 1;
  o.warmup_episodes = 1;
  o.fault_probability = 0.0;
  o.port_base = 26410;
  o.sim_config = testing::SourceConfigFile("sim.yaml");
  o.robot_config = testing::SourceConfigFile("robot.yaml");
  std::vector<SoakEpisode> seen;
  const SoakReport r = RunSoak(o, [&seen](const SoakEpisode& e) { seen.push_back(e); });
  ASSERT_EQ(r.episodes, 2);
  ASSERT_EQ(seen.size(), 2u);
  EXPECT_EQ(seen[0].index, 0);
  EXPECT_NE(seen[0].scene_seed, seen[1].scene_seed);
  EXPECT_EQ(r.with_fault, 0);
  int ended = 0;
  for (const auto& [reason, n] : r.reasons) ended += n;
  EXPECT_EQ(ended, 2);  // every episode counted under its end reason
  ASSERT_EQ(r.rss.size(), 2u);
  EXPECT_EQ(r.rss[1].episodes_done, 2);
  EXPECT_GT(r.rss[1].rss_kib, 0);
  EXPECT_GT(r.rss[1].heap_in_use_kib, 0);
  EXPECT_EQ(r.rss_growth_after_warmup_kib, r.rss[1].rss_kib - r.rss[0].rss_kib);
  EXPECT_EQ(r.heap_growth_after_warmup_kib, r.rss[1].heap_in_use_kib - r.rss[0].heap_in_use_kib);
  // One episode in each window (sample_every 1): the medians are those samples.
  EXPECT_EQ(r.rss_median_growth_kib, r.rss_growth_after_warmup_kib);
  EXPECT_EQ(r.heap_median_growth_kib, r.heap_growth_after_warmup_kib);
}

TEST(Soak, AMissingConfigurationIsAnErrorNamingIt) {
  SoakOptions o;
  o.episodes = 1;
  o.sim_config = "/nonexistent/sim.yaml";
  o.robot_config = testing::SourceConfigFile("robot.yaml");
  const std::string error = testing::ErrorOf([&] { RunSoak(o, nullptr); });
  EXPECT_NE(error.find("/nonexistent/sim.yaml"), std::string::npos) << error;
}

}  // namespace
}  // namespace foresight::bench
