// Episodes through the controller: rt::Controller in lockstep with bench::SimRobot (virtual time,
// iteration budgets, fixed seeds).
#include "foresight/bench/sim_robot.hpp"

#include "foresight/bench/retrieval.hpp"
#include "foresight/drivers/device_config.hpp"
#include "foresight/sim_hil/suites.hpp"
#include "test_files.hpp"

#include <gtest/gtest.h>

namespace foresight::bench {
namespace {

EpisodeConfig Deterministic() {
  EpisodeConfig c;
  c.planner = PlannerKind::kMcts;
  c.iteration_budget = 40;
  c.threads = 1;
  c.collision_margin_m = 0.001;
  return c;
}

TEST(SimRobot, AnEpisodeThroughTheControllerRetrievesTheTargetOfASimpleScene) {
  const sim_hil::Scenario scene = sim_hil::LoadScenario(sim_hil::SuiteFiles("vft-simple")[0]);
  const EpisodeResult r = RunControllerEpisode(scene, "vft-simple", 0, Deterministic());
  EXPECT_TRUE(r.success) << r.reason;
  EXPECT_EQ(r.through, "controller");
  EXPECT_GE(r.actions, 1);
  EXPECT_EQ(r.grasp_successes, 1);
  ASSERT_EQ(r.decision_ms.size(), static_cast<std::size_t>(r.actions));
  // The arm moved, over many control cycles, and the bus carried its frames.
  EXPECT_GT(r.motion_s, 1.0);
  EXPECT_GT(r.cycles, 1000);
  EXPECT_NE(r.frames_hash, 0u);
  // Each push was predicted with the planner's model and checked against the settled scene.
  ASSERT_GE(r.pushes, 1);
  EXPECT_FALSE(r.prediction_error_mm.empty());
  EXPECT_EQ(r.prediction_unobserved, 0);
  const nlohmann::json j = ToJson(r);
  const double mean_mm = j["prediction_error_mm_mean"].get<double>(),
               p90_mm = j["prediction_error_mm_p90"].get<double>();
  // The model is not the world, but it is within centimetres of it in a simple scene.
  EXPECT_GT(mean_mm, 0.0);
  EXPECT_LT(p90_mm, 30.0);
}

TEST(SimRobot, TheSameSeedGivesABitIdenticalEpisodeAndCanLog) {
  const sim_hil::Scenario scene = sim_hil::LoadScenario(sim_hil::SuiteFiles("vft-hard")[0]);
  const EpisodeResult a = RunControllerEpisode(scene, "vft-hard", 3, Deterministic());
  const EpisodeResult b = RunControllerEpisode(scene, "vft-hard", 3, Deterministic());
  // Everything but the wall-clock timings, the hash of every CAN frame on the bus included.
  auto deterministic = [](const EpisodeResult& e) {
    nlohmann::json j = ToJson(e);
    for (const char* wall : {"decision_ms", "plan_latency_ms", "cycle_compute_us_p99"}) j.erase(wall);
    return j;
  };
  EXPECT_EQ(deterministic(a), deterministic(b));
  EXPECT_EQ(a.frames_hash, b.frames_hash);
  EXPECT_EQ(a.action_observed_ns, b.action_observed_ns);
  EXPECT_EQ(a.action_done_ns, b.action_done_ns);
  // Another trial (other start poses) is another episode.
  const EpisodeResult c = RunControllerEpisode(scene, "vft-hard", 4, Deterministic());
  EXPECT_NE(a.frames_hash, c.frames_hash);
}

// The robot's way of seeing: rendered frames (with the depth noise) through the controller's
// perception thread, in lockstep, and still bit-identical for one seed.
TEST(SimRobot, WithCameraFramesThroughThePerceptionThreadTheEpisodeRetrievesAndRepeatsExactly) {
  const sim_hil::Scenario scene = sim_hil::LoadScenario(sim_hil::SuiteFiles("vft-simple")[0]);
  sim_hil::CameraConfig camera;
  camera.noise.enabled = true;
  camera.noise.seed = 7;
  const EpisodeResult a = RunControllerEpisode(scene, "vft-simple", 0, Deterministic(), camera);
  EXPECT_TRUE(a.success) << a.reason;
  EXPECT_EQ(a.observe, "perception");
  EXPECT_EQ(a.grasp_successes, 1);
  const EpisodeResult b = RunControllerEpisode(scene, "vft-simple", 0, Deterministic(), camera);
  EXPECT_EQ(a.frames_hash, b.frames_hash);
  EXPECT_EQ(a.action_observed_ns, b.action_observed_ns);
  // The frames decide: the ground truth gives another episode on the bus.
  const EpisodeResult truth = RunControllerEpisode(scene, "vft-simple", 0, Deterministic());
  EXPECT_EQ(truth.observe, "ground-truth");
  EXPECT_NE(a.frames_hash, truth.frames_hash);
}

// The decision hook (what foresight demo draws its storyboard with) sees every decision the
// mission acts on, in order, before its motion runs: the arm has not moved since the frame.
TEST(SimRobot, TheDecisionHookSeesEachDecisionBeforeItsMotion) {
  const sim_hil::Scenario scene = sim_hil::LoadScenario(sim_hil::SuiteFiles("vft-hard")[0]);
  const EpisodeConfig episode = Deterministic();
  sim_hil::WorldConfig wc;
  wc.collision_margin_m = episode.collision_margin_m;
  sim_hil::ReferenceWorld world(scene, wc, sim_hil::Perturbation{0});
  const std::unique_ptr<anytime_mcts::PushPlanner> planner = MakeEpisodePlanner(episode, 0);
  rt::ControllerConfig cc;
  cc.devices = drivers::LoadDeviceConfig(foresight::testing::SourceConfigFile("drives.yaml"));
  cc.mission.budget = anytime_mcts::DecisionBudget(episode.planner, 200.0, episode.iteration_budget, std::nullopt);
  SimulatedCell cell(world, cc, *planner, 1);
  std::vector<int> seen_actions;
  std::vector<double> motion_at_decision_s;
  cell.controller().SetDecisionHook([&](const rt::Observation& seen, const anytime_mcts::Plan&, int action) {
    EXPECT_TRUE(seen.target_found);
    seen_actions.push_back(action);
    motion_at_decision_s.push_back(cell.robot().motion_s());
  });
  const rt::ControllerReport report = cell.controller().Run();
  ASSERT_TRUE(report.mission.success) << report.mission.reason;
  ASSERT_EQ(static_cast<int>(seen_actions.size()), report.mission.actions);
  for (std::size_t k = 0; k < seen_actions.size(); ++k) EXPECT_EQ(seen_actions[k], static_cast<int>(k) + 1);
  // The first decision comes before any action's motion (bring-up and homing only), the later
  // ones after more motion each.
  for (std::size_t k = 1; k < motion_at_decision_s.size(); ++k)
    EXPECT_GT(motion_at_decision_s[k], motion_at_decision_s[k - 1]);
  EXPECT_LT(motion_at_decision_s.front(), cell.robot().motion_s());
}

}  // namespace
}  // namespace foresight::bench
