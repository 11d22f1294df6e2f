#include "foresight/rt/mission.hpp"

#include "lockstep_rig.hpp"

#include <gtest/gtest.h>

namespace foresight::rt {
namespace {

using testing::Rig;
using Plan = anytime_mcts::Plan;

class ScriptedObserver final : public Observer {
 public:
  explicit ScriptedObserver(std::vector<Observation> script) : script_(std::move(script)) {}
  Observation Observe(std::int64_t) override { return script_[std::min(calls++, script_.size() - 1)]; }
  std::size_t calls = 0;

 private:
  std::vector<Observation> script_;
};

class ScriptedPlanner final : public anytime_mcts::PushPlanner {
 public:
  explicit ScriptedPlanner(std::vector<anytime_mcts::Plan> script) : script_(std::move(script)) {}
  anytime_mcts::Plan Plan(const models::PlanarWorld&, const anytime_mcts::Budget&) override {
    return script_[std::min(calls++, script_.size() - 1)];
  }
  void Stop() override {}
  std::size_t calls = 0;

 private:
  std::vector<anytime_mcts::Plan> script_;
};

// The target alone at (x, y) of the world frame (the workspace is x 0.276..0.724, y -0.224..0.224).
Observation Seen(bool found, bool held = false, double x = 0.5, double y = 0.0) {
  Observation o;
  o.target_found = found;
  o.target_held = held;
  o.world.state.num_objects = 1;
  o.world.state.pose(0) = {x, y, 0.0};
  return o;
}

Plan PushPlan(double x, double y, double direction_rad, double length_m) {
  Plan p;
  p.kind = Plan::Kind::kPush;
  p.pushes[0].start_W = {x, y};
  p.pushes[0].direction_rad = direction_rad;
  p.pushes[0].length_m = length_m;
  p.num_pushes = 1;
  return p;
}

Plan GraspPlan(double x, double y, double yaw, double opening_m) {
  Plan p;
  p.kind = Plan::Kind::kGraspNow;
  p.grasp.pose_W = {x, y, yaw};
  p.grasp.opening_m = opening_m;
  p.grasp.score = 1.0;
  return p;
}

// Runs a mission against the lockstep rig on a cycle thread with a virtual clock.
MissionResult RunMission(Rig& rig, Observer& observer, anytime_mcts::PushPlanner& planner) {
  VirtualClock clock(TimePoint(Nanoseconds(0)));
  CycleConfig cc;
  cc.period = Nanoseconds(rig.config.bus.CyclePeriodNs());
  cc.realtime.fifo_priority = 0;
  MissionConfig mc;
  mc.budget.iterations = 1;
  Mission mission(mc, clock, rig.commands, rig.state, observer, planner);
  mission.SetLockstepClock(&clock);
  rig.cycle.SetLockstepClock(&clock);
  clock.Hold(true);  // the protocol: time starts when the mission has sent its first command
  CycleThread thread(clock, cc);
  thread.Start(rig.cycle);
  const MissionResult r = mission.Run();
  clock.Hold(false);
  thread.Stop();
  return r;
}

TEST(Mission, PushesThenGraspsThroughTheCycle) {
  Rig rig;
  rig.plant.kinematics = &rig.kinematics;
  ScriptedObserver observer({Seen(true), Seen(true), Seen(true, true)});
  ScriptedPlanner planner({PushPlan(0.40, 0.05, 0.0, 0.08), GraspPlan(0.46, -0.02, 0.3, 0.065)});
  const MissionResult r = RunMission(rig, observer, planner);
  EXPECT_TRUE(r.success) << r.reason;
  EXPECT_EQ(r.reason, "success");
  EXPECT_EQ(r.actions, 2);
  EXPECT_EQ(r.pushes, 1);
  EXPECT_EQ(r.grasp_attempts, 1);
  EXPECT_EQ(r.grasp_successes, 1);
  ASSERT_EQ(r.log.size(), 2u);
  EXPECT_TRUE(r.log[1].grasp && r.log[1].held);
  // The emulated arm went along the push line at the push height and down to the grasp.
  double push_end = 1.0, grasp_point = 1.0, lowest = 1.0;
  for (const Eigen::Vector3d& p : rig.plant.tool_path) {
    push_end = std::min(push_end, (p - Eigen::Vector3d(0.48, 0.05, 0.01)).norm());
    grasp_point = std::min(grasp_point, (p - Eigen::Vector3d(0.46, -0.02, 0.005)).norm());
    lowest = std::min(lowest, p.z());
    EXPECT_TRUE(ToolBox{}.Contains(p)) << p.transpose();
  }
  EXPECT_LT(push_end, 0.003);
  EXPECT_LT(grasp_point, 0.003);
  EXPECT_NEAR(lowest, 0.005, 0.002);
  EXPECT_EQ(planner.calls, 2u);
  EXPECT_EQ(observer.calls, 3u);
}

TEST(Mission, AFailedGraspLetsGoAndTriesAgainUpToTheActionCap) {
  Rig rig;
  ScriptedObserver observer({Seen(true)});  // never held
  ScriptedPlanner planner({GraspPlan(0.45, 0.0, 0.0, 0.065)});
  MissionResult r = RunMission(rig, observer, planner);
  EXPECT_FALSE(r.success);
  EXPECT_EQ(r.reason, "max_actions");
  EXPECT_EQ(r.actions, 15);
  EXPECT_EQ(r.grasp_attempts, 15);
}

TEST(Mission, EndsWhenTheTargetIsNotSeenOrOutOfTheWorkspaceOrAMotionIsOutOfReach) {
  {
    Rig rig;
    ScriptedObserver observer({Seen(false)});
    ScriptedPlanner planner({GraspPlan(0.45, 0.0, 0.0, 0.065)});
    const MissionResult r = RunMission(rig, observer, planner);
    EXPECT_EQ(r.reason, "target_not_found");
    EXPECT_EQ(r.actions, 0);
    EXPECT_EQ(planner.calls, 0u);
  }
  {
    Rig rig;
    ScriptedObserver observer({Seen(true, false, 0.80, 0.0)});  // pushed past the workspace's far edge
    ScriptedPlanner planner({GraspPlan(0.45, 0.0, 0.0, 0.065)});
    const MissionResult r = RunMission(rig, observer, planner);
    EXPECT_EQ(r.reason, "target_left_workspace");
    EXPECT_EQ(r.actions, 0);
    EXPECT_EQ(planner.calls, 0u);
  }
  {
    Rig rig;
    ScriptedObserver observer({Seen(true)});
    ScriptedPlanner planner({PushPlan(1.40, 0.0, 0.0, 0.05)});  // 1.4 m away: beyond the arm's reach
    const MissionResult r = RunMission(rig, observer, planner);
    EXPECT_FALSE(r.success);
    EXPECT_EQ(r.reason, "fault: a motion target is out of reach");
    EXPECT_EQ(r.actions, 1);
  }
}

}  // namespace
}  // namespace foresight::rt
