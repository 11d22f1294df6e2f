#include "foresight/bench/retrieval.hpp"

#include <gtest/gtest.h>

namespace foresight::bench {
namespace {

using Plan = anytime_mcts::Plan;
using models::ShapeClass;

// Plays a fixed list of plans, the last one again once the list is used up.
class ScriptedPlanner final : public anytime_mcts::PushPlanner {
 public:
  explicit ScriptedPlanner(std::vector<anytime_mcts::Plan> script) : script_(std::move(script)) {}
  anytime_mcts::Plan Plan(const models::PlanarWorld&, const anytime_mcts::Budget&) override {
    ++calls;
    return script_[std::min(next_++, script_.size() - 1)];
  }
  void Stop() override {}
  int calls = 0;

 private:
  std::vector<anytime_mcts::Plan> script_;
  std::size_t next_ = 0;
};

Plan GraspAt(double x, double y, double yaw, double opening = 0.085) {
  Plan p;
  p.kind = Plan::Kind::kGraspNow;
  p.grasp.pose_W = {x, y, yaw};
  p.grasp.opening_m = opening;
  return p;
}

Plan PushFrom(double x, double y, double direction_rad, double length_m) {
  Plan p;
  p.kind = Plan::Kind::kPush;
  p.pushes[0].start_W = {x, y};
  p.pushes[0].direction_rad = direction_rad;
  p.pushes[0].length_m = length_m;
  p.num_pushes = 1;
  return p;
}

sim_hil::Scenario Scene(std::initializer_list<std::array<double, 2>> cubes) {
  sim_hil::Scenario s;
  s.source = "scene.txt";
  for (const auto& xy : cubes) {
    sim_hil::SceneObject o;
    o.shape = ShapeClass::kCube;
    o.rgb = s.objects.empty() ? sim_hil::kTargetRgb : Eigen::Vector3d(0.9, 0.5, 0.2);
    o.p_W = {xy[0], xy[1], 0.0225};
    o.line = static_cast<int>(s.objects.size()) + 1;
    s.objects.push_back(o);
  }
  return s;
}

EpisodeResult RunScripted(const sim_hil::Scenario& scene, std::vector<Plan> script, int* calls = nullptr) {
  ScriptedPlanner planner(std::move(script));
  EpisodeResult r = RunEpisode(scene, "test", 0, EpisodeConfig{}, nullptr, {}, &planner);
  if (calls) *calls = planner.calls;
  return r;
}

TEST(RunEpisode, ABlockedGraspIsAnActionAndAGraspAttempt) {
  // A neighbour 2 mm beside the target's +y face: fingers closing along y land on it.
  const sim_hil::Scenario scene = Scene({{0.5, 0.0}, {0.5, 0.047}});
  const EpisodeResult r = RunScripted(scene, {GraspAt(0.5, 0.0, models::kPi / 2), GraspAt(0.5, 0.0, 0.0, 0.065)});
  ASSERT_EQ(r.grasp_records.size(), 2u);
  EXPECT_TRUE(r.grasp_records[0].blocked);
  EXPECT_FALSE(r.grasp_records[0].success);
  EXPECT_TRUE(r.grasp_records[1].success);
  EXPECT_EQ(r.actions, 2);
  EXPECT_EQ(r.grasp_attempts, 2);
  EXPECT_EQ(r.grasp_successes, 1);
  EXPECT_EQ(r.pushes, 0);
  EXPECT_TRUE(r.success);
  EXPECT_EQ(r.reason, "success");
  EXPECT_EQ(r.decision_ms.size(), 2u);
}

TEST(RunEpisode, FailedGraspsCountUpToTheActionCap) {
  // Grasping empty table never lifts the target: fifteen attempts, then the episode ends.
  int calls = 0;
  const EpisodeResult r = RunScripted(Scene({{0.5, 0.0}}), {GraspAt(0.4, 0.15, 0.0)}, &calls);
  EXPECT_EQ(calls, 15);
  EXPECT_EQ(r.actions, 15);
  EXPECT_EQ(r.grasp_attempts, 15);
  EXPECT_EQ(r.grasp_successes, 0);
  EXPECT_FALSE(r.grasp_records.front().blocked);
  EXPECT_FALSE(r.grasp_records.front().target_lifted);
  EXPECT_FALSE(r.success);
  EXPECT_EQ(r.reason, "max_actions");
  const nlohmann::json j = ToJson(r);
  EXPECT_EQ(j["actions"], 15);
  EXPECT_EQ(j["reason"], "max_actions");
  EXPECT_EQ(j["collision_margin_mm"], 0.0);
}

TEST(RunEpisode, PushesCountAndTheCapStopsThem) {
  // Pushes through empty table: each is an action and recorded with its prediction.
  int calls = 0;
  const EpisodeResult r = RunScripted(Scene({{0.5, 0.0}}), {PushFrom(0.4, 0.15, 0.0, 0.05)}, &calls);
  EXPECT_EQ(calls, 15);
  EXPECT_EQ(r.pushes, 15);
  EXPECT_EQ(r.grasp_attempts, 0);
  EXPECT_EQ(r.reason, "max_actions");
  ASSERT_EQ(r.push_records.size(), 15u);
  EXPECT_FALSE(r.push_records[0].blocked);
  EXPECT_EQ(r.push_records[0].observed.size(), 1u);
}

TEST(RunEpisode, TheTargetLeavingTheWorkspaceEndsTheEpisode) {
  // The target 4 cm inside the +x edge, pushed 10 cm outward: lost after one action.
  const models::Workspace ws;
  int calls = 0;
  const EpisodeResult r = RunScripted(Scene({{ws.x_max_m - 0.04, 0.0}}),
                                      {PushFrom(ws.x_max_m - 0.09, 0.0, 0.0, 0.10), GraspAt(0.5, 0.0, 0.0)}, &calls);
  EXPECT_EQ(calls, 1);
  EXPECT_EQ(r.actions, 1);
  EXPECT_EQ(r.pushes, 1);
  EXPECT_FALSE(r.success);
  EXPECT_EQ(r.reason, "target_left_workspace");
}

TEST(PlannerLabel, SaysWhatRan) {
  EpisodeConfig c;
  EXPECT_EQ(PlannerLabel(c), "MCTS, 200 ms per decision, 2 thread(s)");
  c.planner = PlannerKind::kGreedy;
  EXPECT_EQ(PlannerLabel(c), "greedy: every first push on every object, 2 thread(s), no deadline");
  c.planner = PlannerKind::kVft150;
  EXPECT_EQ(PlannerLabel(c), "published configuration: 150 iterations, depth 4, 1 thread, no deadline");
  c.planner = PlannerKind::kMcts;
  c.threads = 1;
  c.model_call_budget = 800;
  c.overrides = {ParseSettingOverride("robust_samples=1"), ParseSettingOverride("sure_clearance_mm=2.5")};
  EXPECT_EQ(PlannerLabel(c),
            "MCTS, 800 model calls per decision, 1 thread(s) [robust_samples=1, sure_clearance_mm=2.5]");
  EXPECT_EQ(SettingsText(c.overrides), "robust_samples=1, sure_clearance_mm=2.5");
}

TEST(ParseSettingOverride, NamesWhatIsWrong) {
  EXPECT_EQ(ParseSettingOverride("polish_clearance_mm=0").value, 0.0);
  try {
    ParseSettingOverride("robust=2");
    FAIL();
  } catch (const std::invalid_argument& e) {
    EXPECT_STREQ(e.what(),
                 "'robust=2': expected NAME=VALUE with NAME one of robust_samples, robust_pusher_friction, "
                 "polish_clearance_mm, sure_clearance_mm, prefer_pads_flat, search_sure_clearance_mm, near_target_mm, "
                 "root_widening_k");
  }
  try {
    ParseSettingOverride("robust_samples=two");
    FAIL();
  } catch (const std::invalid_argument& e) {
    EXPECT_STREQ(e.what(), "'robust_samples=two': the value 'two' is not a finite number");
  }
}

}  // namespace
}  // namespace foresight::bench
