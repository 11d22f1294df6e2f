#include "foresight/rt/mission.hpp"
#include "foresight/rt/decision.hpp"

#include "lockstep_rig.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <chrono>
#include <optional>

namespace foresight::rt {
namespace {

using testing::Rig;
using Plan = anytime_mcts::Plan;

class ScriptedObserver final : public Observer {
 public:
  explicit ScriptedObserver(std::vector<Observation> script) : script_(std::move(script)) {}
  // Stamped with the asked time unless the script gives one (a stale frame).
  Observation Observe(std::int64_t not_before_ns) override {
    Observation o = script_[std::min(calls++, script_.size() - 1)];
    if (o.capture_ns == 0) o.capture_ns = not_before_ns;
    return o;
  }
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

// The target alone at (x, y) of the world frame (the workspace is x 0.276..0.724, y -0.224..0.224),
// by default away from where the scripted plans move the arm.
Observation Seen(bool found, bool held = false, double x = 0.65, double y = -0.15) {
  Observation o;
  o.target_found = found;
  o.target_held = held;
  o.world.scene.objects.push_back(
      models::MakeUnknownObjectModel(models::Footprint(models::ConvexPolygon::Box({0, 0}, 0.0225, 0.0225)), 0.045));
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
MissionResult RunMission(Rig& rig, Observer& observer, anytime_mcts::PushPlanner& planner,
                         std::optional<MissionConfig> config = std::nullopt, bool dry_run = false,
                         std::vector<std::string>* log = nullptr) {
  VirtualClock clock(TimePoint(Nanoseconds(0)));
  CycleConfig cc;
  cc.period = Nanoseconds(rig.config.bus.CyclePeriodNs());
  cc.realtime.fifo_priority = 0;
  MissionConfig mc;
  mc.budget.iterations = 1;
  if (config) mc = *config;
  for (const drivers::NodeConfig& n : rig.config.nodes) mc.node_names.push_back(n.name);
  Mission mission(mc, clock, rig.commands, rig.state, observer, planner);
  mission.SetLockstepClock(&clock);
  if (log != nullptr) mission.SetLog([log](const std::string& line) { log->push_back(line); });
  if (dry_run) {
    mission.SetMotionModel(&rig.kinematics, drivers::MotionLimitsFromConfig(rig.config),
                           1.0 / rig.config.bus.cycle_rate_hz, ToolBox{});
  }
  rig.cycle.SetLockstepClock(&clock);
  clock.Hold(true);  // the protocol: time starts when the mission has sent its first command
  CycleThread thread(clock, cc);
  thread.Start(rig.cycle);
  MissionResult r = mission.Run();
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

// The planner's clock, moved only by the planner below: lateness without wall-clock waits.
class StepClock final : public anytime_mcts::TimeSource {
 public:
  std::chrono::steady_clock::time_point Now() const override { return t; }
  std::chrono::steady_clock::time_point t{};
};

class LatePlanner final : public anytime_mcts::PushPlanner {
 public:
  LatePlanner(StepClock& clock, double late_ms, anytime_mcts::Plan plan)
      : clock_(clock), late_ms_(late_ms), plan_(std::move(plan)) {}
  anytime_mcts::Plan Plan(const models::PlanarWorld&, const anytime_mcts::Budget&) override {
    clock_.t += std::chrono::duration_cast<std::chrono::steady_clock::duration>(
        std::chrono::duration<double, std::milli>(late_ms_));
    return plan_;
  }
  void Stop() override {}

 private:
  StepClock& clock_;
  double late_ms_;
  anytime_mcts::Plan plan_;
};

TEST(Mission, APlanLaterThanBudgetPlusFiveMillisecondsIsDiscardedForTheFallbackPush) {
  // Planned: a push along y at x 0.40; the fallback known at the search's start: along x at y 0.05.
  Plan planned = PushPlan(0.40, -0.05, 1.5708, 0.08);
  planned.fallback_push = PushPlan(0.40, 0.05, 0.0, 0.08).pushes[0];
  planned.has_fallback = true;
  for (const double late_ms : {14.0, 16.0}) {
    Rig rig;
    rig.plant.kinematics = &rig.kinematics;
    StepClock clock;
    LatePlanner planner(clock, late_ms, planned);
    ScriptedObserver observer({Seen(true)});
    MissionConfig mc;
    mc.budget.time_ms = 10.0;
    mc.budget.clock = &clock;
    mc.max_actions = 1;
    const MissionResult r = RunMission(rig, observer, planner, mc);
    ASSERT_EQ(r.log.size(), 1u);
    const bool late = late_ms > 15.0;
    EXPECT_EQ(r.discarded_plans, late ? 1 : 0) << late_ms;
    EXPECT_EQ(r.fallbacks_used, late ? 1 : 0) << late_ms;
    EXPECT_EQ(r.log[0].discarded, late);
    EXPECT_NEAR(r.log[0].decision_ms, late_ms, 1e-9);
    // The arm ran the fallback's line when late, the planned one otherwise.
    const Eigen::Vector3d end = late ? Eigen::Vector3d(0.48, 0.05, 0.01) : Eigen::Vector3d(0.40, 0.03, 0.01);
    double closest = 1.0;
    for (const Eigen::Vector3d& p : rig.plant.tool_path) closest = std::min(closest, (p - end).norm());
    EXPECT_LT(closest, 0.003) << late_ms;
  }
}

TEST(Mission, AStarvedSearchGivesWayToTheHeuristicPush) {
  // A push from 3 iterations in time (a starved budget): the fallback runs; from 8, the plan.
  for (const std::int64_t iterations : {3, 8}) {
    Plan planned = PushPlan(0.40, -0.05, 1.5708, 0.08);
    planned.fallback_push = PushPlan(0.40, 0.05, 0.0, 0.08).pushes[0];
    planned.has_fallback = true;
    planned.stats.iterations = iterations;
    Rig rig;
    rig.plant.kinematics = &rig.kinematics;
    StepClock clock;
    LatePlanner planner(clock, 1.0, planned);
    ScriptedObserver observer({Seen(true)});
    MissionConfig mc;
    mc.budget.time_ms = 10.0;
    mc.budget.clock = &clock;
    mc.max_actions = 1;
    const MissionResult r = RunMission(rig, observer, planner, mc);
    const bool starved = iterations < rt::kStarvedIterations;
    EXPECT_EQ(r.starved_plans, starved ? 1 : 0) << iterations;
    EXPECT_EQ(r.fallbacks_used, starved ? 1 : 0) << iterations;
    EXPECT_EQ(r.discarded_plans, 0) << iterations;
    const Eigen::Vector3d end = starved ? Eigen::Vector3d(0.48, 0.05, 0.01) : Eigen::Vector3d(0.40, 0.03, 0.01);
    double closest = 1.0;
    for (const Eigen::Vector3d& p : rig.plant.tool_path) closest = std::min(closest, (p - end).norm());
    EXPECT_LT(closest, 0.003) << iterations;
  }
}

TEST(Mission, APushWhoseSweepWouldHitATallObjectIsRefusedAndNeverRuns) {
  Rig rig;
  rig.plant.kinematics = &rig.kinematics;
  Observation seen = Seen(true, false, 0.40, 0.15);
  seen.world.scene.objects.push_back(
      models::MakeUnknownObjectModel(models::Footprint(models::ConvexPolygon::Box({0, 0}, 0.025, 0.025)), 0.20));
  seen.world.state.pose(seen.world.state.num_objects++) = {0.50, 0.05, 0.0};
  ScriptedObserver observer({seen});
  ScriptedPlanner planner({PushPlan(0.40, 0.05, 0.0, 0.12)});  // straight into the 20 cm object
  const MissionResult r = RunMission(rig, observer, planner);
  EXPECT_FALSE(r.success);
  EXPECT_EQ(r.reason, "safety_refused: push line: the body would hit object 1 (0.200 m tall)");
  EXPECT_EQ(r.safety_refusals, 1);
  EXPECT_EQ(r.actions, 0);
  // The arm never left its home height.
  double lowest = 1.0;
  for (const Eigen::Vector3d& p : rig.plant.tool_path) lowest = std::min(lowest, p.z());
  EXPECT_GT(lowest, 0.29);
}

// The target alone (Seen), and a square block of side 2 * half_m, height_m tall at (x, y) (object 1).
Observation SeenWithBlock(double x, double y, double half_m, double height_m) {
  Observation o = Seen(true);
  o.world.scene.objects.push_back(
      models::MakeUnknownObjectModel(models::Footprint(models::ConvexPolygon::Box({0, 0}, half_m, half_m)), height_m));
  o.world.state.pose(o.world.state.num_objects++) = {x, y, 0.0};
  return o;
}

double LowestTool(const Rig& rig) {
  double lowest = 1.0;
  for (const Eigen::Vector3d& p : rig.plant.tool_path) lowest = std::min(lowest, p.z());
  return lowest;
}

TEST(Mission, AnObjectBesideTheTravelLineThatTheGripperClearsButTheWristDoesNotIsRefusedAndNeverRuns) {
  // Travel from home (0.45, 0) to above (0.30, 0) at the safe height; the 0.30 m block stands
  // 38 mm beside that line: clear of the gripper's body, not of the last wrist above it.
  MissionConfig mc;
  mc.budget.iterations = 1;
  mc.max_actions = 1;
  // Refused, and nothing ran; a block of the usual height there does not stop the same push.
  for (const double height_m : {0.30, 0.046}) {
    const bool tall = height_m > 0.1;
    Rig rig;
    rig.plant.kinematics = &rig.kinematics;
    ScriptedObserver observer({SeenWithBlock(0.38, 0.058, 0.02, height_m)});
    ScriptedPlanner planner({PushPlan(0.30, 0.0, 0.0, 0.05)});
    const MissionResult r = RunMission(rig, observer, planner, mc, /*dry_run=*/true);
    EXPECT_EQ(r.reason, tall ? "safety_refused: travel: the wrist 3 would hit object 1 (0.300 m tall)" : "max_actions");
    EXPECT_EQ(r.safety_refusals, tall ? 1 : 0);
    EXPECT_EQ(r.actions, tall ? 0 : 1);
    EXPECT_GT(LowestTool(rig), tall ? 0.29 : 0.0);  // refused: the arm never left its home height
  }
}

TEST(Mission, TheGripperIsCheckedAlongTheTravelAndTheReturnAtTheSafeHeight) {
  struct Case {
    Plan plan;
    Observation seen;
    const char* reason;
  };
  const Case cases[] = {
      // On the way out, from home to above the push's start (the push itself goes along y).
      {PushPlan(0.30, 0.0, 1.5708, 0.05), SeenWithBlock(0.38, 0.0, 0.02, 0.15),
       "safety_refused: travel: the pads would hit object 1 (0.150 m tall)"},
      // On the way back from the push's end: the block stands clear of the push itself.
      {PushPlan(0.40, -0.10, 0.0, 0.15), SeenWithBlock(0.52, -0.04, 0.02, 0.12),
       "safety_refused: return: the pads would hit object 1 (0.120 m tall)"},
  };
  for (const Case& c : cases) {
    Rig rig;
    rig.plant.kinematics = &rig.kinematics;
    ScriptedObserver observer({c.seen});
    ScriptedPlanner planner({c.plan});
    const MissionResult r = RunMission(rig, observer, planner, std::nullopt, /*dry_run=*/true);
    EXPECT_EQ(r.reason, c.reason);
    EXPECT_EQ(r.actions, 0);
    EXPECT_GT(LowestTool(rig), 0.29);
  }
}

TEST(Mission, StalePerceptionHoldsAndLooksAgainInsteadOfMovingBlind) {
  Observation stale = Seen(true);
  stale.capture_ns = 1;  // taken long before the arm got home
  {
    // Two stale frames, then a fresh one: the mission holds, then goes on.
    Rig rig;
    ScriptedObserver observer({stale, stale, Seen(true), Seen(true, true)});
    ScriptedPlanner planner({GraspPlan(0.45, 0.0, 0.0, 0.065)});
    const MissionResult r = RunMission(rig, observer, planner);
    EXPECT_TRUE(r.success) << r.reason;
    EXPECT_EQ(r.stale_observations, 2);
    EXPECT_EQ(planner.calls, 1u);
  }
  {
    // Nothing but stale frames: no decision, no motion, the reason says why.
    Rig rig;
    rig.plant.kinematics = &rig.kinematics;
    ScriptedObserver observer({stale});
    ScriptedPlanner planner({GraspPlan(0.45, 0.0, 0.0, 0.065)});
    const MissionResult r = RunMission(rig, observer, planner);
    EXPECT_EQ(r.reason, "perception_stale: no frame taken after the motion ended");
    EXPECT_EQ(r.stale_observations, 3);
    EXPECT_EQ(planner.calls, 0u);
    double lowest = 1.0;
    for (const Eigen::Vector3d& p : rig.plant.tool_path) lowest = std::min(lowest, p.z());
    EXPECT_GT(lowest, 0.29);
  }
}

TEST(Mission, ADriveFaultOrHeartbeatLossMidPushHoldsEveryAxisReportsTheDeviceAndRecovers) {
  for (const std::uint16_t code : {std::uint16_t{0x2310}, std::uint16_t{0}}) {
    SCOPED_TRACE(code == 0 ? "heartbeat loss" : "EMCY 0x2310");
    Rig rig;
    rig.plant.kinematics = &rig.kinematics;
    rig.plant.fault_node = 2;  // elbow
    rig.plant.fault_code = code;
    ScriptedObserver observer({Seen(true), Seen(true), Seen(true), Seen(true, true)});
    ScriptedPlanner planner(
        {PushPlan(0.40, 0.05, 0.0, 0.08), PushPlan(0.40, 0.05, 0.0, 0.08), GraspPlan(0.46, -0.02, 0.3, 0.065)});
    const MissionResult r = RunMission(rig, observer, planner);
    ASSERT_TRUE(rig.plant.fault_injected);
    EXPECT_TRUE(r.success) << r.reason;
    EXPECT_EQ(r.recoveries, 1);
    ASSERT_EQ(r.faults.size(), 1u);
    EXPECT_EQ(r.faults[0].rfind("fault: elbow ", 0), 0u) << r.faults[0];
    EXPECT_NE(r.faults[0].find(code == 0 ? "heartbeat lost" : "emergency (code 0x2310)"), std::string::npos)
        << r.faults[0];
    // Held until the recovery lifts the tool: meanwhile it moves no further than the position
    // loop's lag (the push at 50 mm/s would have gone on), and the gripper keeps its opening.
    // (A silent drive is noticed once its heartbeat timeout, 250 ms, has passed: 63 periods.)
    const std::size_t k = rig.plant.fault_at_path + (code == 0 ? 63 : 0);
    const auto& path = rig.plant.tool_path;
    std::size_t lifted = k;
    while (lifted < path.size() && path[lifted].z() < path[k].z() + 0.001) ++lifted;
    ASSERT_LT(lifted, path.size());
    ASSERT_GE(lifted - k, 10u);  // stopped for 40 ms at least
    EXPECT_LT((path[lifted - 1] - path[k]).norm(), 0.0015);
    EXPECT_LT((path[lifted - 1] - path[k]).norm(), 0.3 * 0.05 * 0.004 * static_cast<double>(lifted - k));
    EXPECT_EQ(rig.plant.gripper_path[lifted - 1], rig.plant.gripper_path[k]);
    // Recovered: the push ran again, to its end.
    double push_end = 1.0;
    for (std::size_t i = k; i < rig.plant.tool_path.size(); ++i) {
      push_end = std::min(push_end, (rig.plant.tool_path[i] - Eigen::Vector3d(0.48, 0.05, 0.01)).norm());
    }
    EXPECT_LT(push_end, 0.003);
  }
}

TEST(Mission, AMotionThatWouldFailIsRefusedBeforeItIsSentAndTheFallbackRuns) {
  // Planned: a push out of the arm's reach; the fallback is within it.
  Plan planned = PushPlan(1.40, 0.0, 0.0, 0.05);
  planned.fallback_push = PushPlan(0.40, 0.05, 0.0, 0.08).pushes[0];
  planned.has_fallback = true;
  Rig rig;
  rig.plant.kinematics = &rig.kinematics;
  ScriptedObserver observer({Seen(true)});
  ScriptedPlanner planner({planned});
  MissionConfig mc;
  mc.budget.iterations = 1;
  mc.max_actions = 1;
  const MissionResult r = RunMission(rig, observer, planner, mc, /*dry_run=*/true);
  EXPECT_EQ(r.safety_refusals, 1);
  EXPECT_EQ(r.actions, 1);
  EXPECT_EQ(r.reason, "max_actions");
  double push_end = 1.0;
  for (const Eigen::Vector3d& p : rig.plant.tool_path)
    push_end = std::min(push_end, (p - Eigen::Vector3d(0.48, 0.05, 0.01)).norm());
  EXPECT_LT(push_end, 0.003);
  // Without a fallback the mission ends before any motion, saying why.
  Rig rig2;
  ScriptedObserver observer2({Seen(true)});
  ScriptedPlanner planner2({PushPlan(1.40, 0.0, 0.0, 0.05)});
  const MissionResult r2 = RunMission(rig2, observer2, planner2, mc, /*dry_run=*/true);
  EXPECT_EQ(r2.reason, "safety_refused: motion: a target is out of reach");
  EXPECT_EQ(r2.actions, 0);
}

TEST(Mission, ARefusedPushGivesWayToTheNextBestPushThatPassesBeforeTheFallback) {
  // Planned and first alternative out of reach; the second alternative and the fallback within.
  Plan planned = PushPlan(1.40, 0.0, 0.0, 0.05);
  planned.alternatives[0] = PushPlan(1.30, 0.0, 0.0, 0.05).pushes[0];
  planned.alternatives[1] = PushPlan(0.40, 0.05, 0.0, 0.08).pushes[0];
  planned.num_alternatives = 2;
  planned.fallback_push = PushPlan(0.40, -0.05, 0.0, 0.08).pushes[0];
  planned.has_fallback = true;
  Rig rig;
  rig.plant.kinematics = &rig.kinematics;
  // A stale frame first: the mission holds once, and the cap still ends it as such.
  Observation stale = Seen(true);
  stale.capture_ns = 1;
  ScriptedObserver observer({stale, Seen(true)});
  ScriptedPlanner planner({planned});
  MissionConfig mc;
  mc.budget.iterations = 1;
  mc.max_actions = 1;
  const MissionResult r = RunMission(rig, observer, planner, mc, /*dry_run=*/true);
  EXPECT_EQ(r.safety_refusals, 1);
  EXPECT_EQ(r.stale_observations, 1);
  EXPECT_EQ(r.actions, 1);
  EXPECT_EQ(r.reason, "max_actions");
  // The arm ran the second alternative's line (ending at x 0.48, y 0.05), not the fallback's.
  double to_alternative = 1.0, to_fallback = 1.0;
  for (const Eigen::Vector3d& p : rig.plant.tool_path) {
    to_alternative = std::min(to_alternative, (p - Eigen::Vector3d(0.48, 0.05, 0.01)).norm());
    to_fallback = std::min(to_fallback, (p - Eigen::Vector3d(0.48, -0.05, 0.01)).norm());
  }
  EXPECT_LT(to_alternative, 0.003);
  EXPECT_GT(to_fallback, 0.02);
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

// The target, and a cube at (0.44, 0.05) in the way of PushPlan(0.40, 0.05, 0, 0.08) below.
Observation SeenWithCube() {
  Observation o = Seen(true);
  o.world.scene.objects.push_back(
      models::MakeObjectModel(models::ShapeClass::kCube, Eigen::Matrix3d::Identity(), nullptr));
  o.world.state.pose(o.world.state.num_objects++) = {0.44, 0.05, 0.0};
  return o;
}

// `before` as the push model says the push leaves it.
Observation AsPredicted(const Observation& before, const models::Push& push) {
  const models::PushModel model(before.world.scene, models::DefaultPushParams());
  Observation after = before;
  model.Predict(before.world.state, push, &after.world.state);
  return after;
}

MissionConfig Predicting(int max_actions = 15) {
  MissionConfig mc;
  mc.budget.iterations = 1;
  mc.max_actions = max_actions;
  mc.push_params = models::DefaultPushParams();
  return mc;
}

const Plan kPushCube = PushPlan(0.40, 0.05, 0.0, 0.08);

TEST(Mission, APushObservedExactlyAsPredictedHasNoPredictionError) {
  Rig rig;
  const Observation after = AsPredicted(SeenWithCube(), kPushCube.pushes[0]);
  ASSERT_GT(after.world.state.pose(1).x_m, 0.48);  // the model pushes the cube along
  ScriptedObserver observer({SeenWithCube(), after, Seen(true, true)});
  ScriptedPlanner planner({kPushCube, GraspPlan(0.46, -0.02, 0.3, 0.065)});
  std::vector<std::string> log;
  const MissionResult r = RunMission(rig, observer, planner, Predicting(), false, &log);
  ASSERT_TRUE(r.success) << r.reason;
  const PushPrediction& p = r.log[0].prediction;
  ASSERT_TRUE(p.checked);
  ASSERT_EQ(p.objects.size(), 2u);
  EXPECT_FALSE(p.objects[0].Moved());  // the target, out of the push's way
  EXPECT_TRUE(p.objects[1].predicted_moved && p.objects[1].observed_moved && p.objects[1].observed);
  for (const ObjectPrediction& o : p.objects) {
    EXPECT_EQ(o.error_m, 0.0) << o.object_id;
    EXPECT_EQ(o.error_rad, 0.0) << o.object_id;
  }
  EXPECT_TRUE(r.log[1].prediction.objects.empty());  // a grasp predicts nothing
  EXPECT_NE(std::find(log.begin(), log.end(),
                      "  prediction: 1 object(s) moved, mean error 0.0 mm / 0.0 deg, worst object 1: 0.0 mm"),
            log.end());
}

TEST(Mission, AnObjectObservedOneCentimetreFromItsPredictionHasTenMillimetresOfError) {
  Rig rig;
  Observation after = AsPredicted(SeenWithCube(), kPushCube.pushes[0]);
  const models::Pose2 predicted = after.world.state.pose(1);
  after.world.state.pose(1).y_m += 0.01;
  ScriptedObserver observer({SeenWithCube(), after, Seen(true, true)});
  ScriptedPlanner planner({kPushCube, GraspPlan(0.46, -0.02, 0.3, 0.065)});
  std::vector<std::string> log;
  const MissionResult r = RunMission(rig, observer, planner, Predicting(), false, &log);
  ASSERT_TRUE(r.success) << r.reason;
  const ObjectPrediction& cube = r.log[0].prediction.objects.at(1);
  EXPECT_EQ(cube.predicted_W.x_m, predicted.x_m);
  EXPECT_NEAR(1000.0 * cube.error_m, 10.0, 1e-9);
  EXPECT_EQ(cube.error_rad, 0.0);
  EXPECT_EQ(r.log[0].prediction.objects[0].error_m, 0.0);
  const PredictionSummary s = SummarizePrediction(r.log[0].prediction);
  EXPECT_EQ(s.moved, 1);
  EXPECT_EQ(s.worst_id, 1);
  EXPECT_NE(std::find(log.begin(), log.end(),
                      "  prediction: 1 object(s) moved, mean error 10.0 mm / 0.0 deg, worst object 1: 10.0 mm"),
            log.end());
}

TEST(Mission, AnObjectMissingFromTheNextObservationIsRecordedAsUnobserved) {
  // Tracked objects (perception's ids): the target is track 7, the cube track 9; the frame after
  // the push lists a new track 12 first and the target, but not the cube. The action cap ends the
  // mission after the push: one more frame is taken to check it.
  Observation before = SeenWithCube();
  before.object_ids = {7, 9};
  Observation after = AsPredicted(before, kPushCube.pushes[0]);
  after.world.scene.objects = {before.world.scene.objects[1], before.world.scene.objects[0]};
  after.world.state.pose(1) = after.world.state.pose(0);
  after.world.state.pose(0) = {0.30, -0.20, 0.0};
  after.world.scene.target = 1;
  after.object_ids = {12, 7};
  Rig rig;
  ScriptedObserver observer({before, after});
  ScriptedPlanner planner({kPushCube});
  std::vector<std::string> log;
  const MissionResult r = RunMission(rig, observer, planner, Predicting(1), false, &log);
  EXPECT_EQ(r.reason, "max_actions");
  EXPECT_EQ(observer.calls, 2u);
  const PushPrediction& p = r.log.at(0).prediction;
  ASSERT_TRUE(p.checked);
  ASSERT_EQ(p.objects.size(), 2u);
  EXPECT_EQ(p.objects[0].object_id, 7);
  EXPECT_TRUE(p.objects[0].observed);
  EXPECT_EQ(p.objects[0].error_m, 0.0);
  EXPECT_EQ(p.objects[1].object_id, 9);
  EXPECT_TRUE(p.objects[1].predicted_moved);
  EXPECT_FALSE(p.objects[1].observed);
  const PredictionSummary s = SummarizePrediction(p);
  EXPECT_EQ(s.moved, 1);
  EXPECT_EQ(s.unobserved, 1);
  EXPECT_NE(std::find(log.begin(), log.end(), "  prediction: 1 object(s) moved, none of them observed"), log.end());
}

}  // namespace
}  // namespace foresight::rt
