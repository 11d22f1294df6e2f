// The mission (not real-time): the retrieval task as a state machine over the control cycle.
// Bring the drives up -> move home -> observe -> decide (grasp when the planner says so, else its
// first push) -> turn the decision into motion primitives -> execute them through the cycle ->
// observe and verify (target held? each object's predicted vs observed pose, MissionAction::
// prediction) -> repeat, until the target is held (done), or 15 actions, a lost target (not
// seen, or out of the workspace), a refused set point or motion, or a fault (failed, with the
// reason). A device fault mid-action (EMCY, heartbeat loss) holds the arm; the mission reports
// the device and the reason, recovers (fault reset, reconfigure, re-enable), goes home and looks
// again, max_recoveries times; an e-stop waits for the operator.
//
// Primitives (the tool point is the middle of the pads' bottom edge; the closing axis is the
// tool's x axis, turned by the yaw about the base z axis). Every move across the scene is a
// straight line, which the safety check and the tool box judge before and while it runs:
//  push:  close the fingers -> turn the closing axis along the push at home -> down to the safe
//         height -> straight to above the start -> descend to the push's height -> push line ->
//         lift to the safe height;
//  grasp: open to Grasp::opening_m -> turn to the grasp yaw at home -> down to the safe height ->
//         straight to above the target -> descend to the grasp height -> close with the force
//         limit -> lift to the safe height (straight up further would stretch the arm into its
//         elbow singularity at the workspace's far edge) and look whether the target came
//         along; if not, open there;
//  return: straight back above home at the safe height -> up to home -> turn to the home yaw.
// The planner works in the world frame W, the arm in its base frame B: X_BW maps one to the other.
//
// One thread. The queue, the state buffer, the clock, the observer and the planner must outlive
// the mission; it is the state buffer's only reader.
#pragma once

#include "foresight/anytime_mcts/planner.hpp"
#include "foresight/rt/clock.hpp"
#include "foresight/rt/control_cycle.hpp"
#include "foresight/rt/controller_profile.hpp"
#include "foresight/rt/observer.hpp"
#include "foresight/rt/prediction.hpp"
#include "foresight/rt/safety.hpp"

#include <atomic>
#include <functional>
#include <memory>
#include <optional>
#include <string>
#include <vector>

namespace foresight::rt {

struct MissionConfig {
  // Tool point above the table for moves over the scene: it clears two stacked blocks (2 x 47 mm
  // with the collision margin); higher lines reach the elbow singularity at the workspace's far
  // edge for more yaws (kinematics alone: no scene).
  double safe_height_m = 0.10;
  double grasp_height_m = 0.005;   // ... while closing on the target
  double push_speed_m_s = 0.05;    // quasi-static
  double travel_speed_m_s = 0.25;  // straight moves at the safe height
  double grasp_force_n = 40.0;
  Eigen::Vector3d home_B_m{0.45, 0.0, 0.30};  // tool point between actions, out of the camera's way
  double home_yaw_rad = 0.0;
  int max_actions = 15;
  int observe_attempts = 3;                      // frames to wait for a fresh one showing the target
  int max_recoveries = 1;                        // device faults recovered from (then: the mission ends)
  std::int64_t recovery_retry_ns = 500'000'000;  // a recovery asked again this often while the fault persists
  // Per decision (time_ms counts from the request, on budget.clock); a plan later than
  // time_ms + 5 ms is discarded for the planner's fallback push.
  anytime_mcts::Budget budget;
  std::int64_t step_timeout_ns = 60'000'000'000;     // bring-up, one action's motion
  Eigen::Vector2d p_BW_m = Eigen::Vector2d::Zero();  // the world origin in the base frame (planar)
  double yaw_BW_rad = 0.0;
  std::vector<std::string> node_names;  // by node index, to name a faulty device (Controller fills it)
  SafetyConfig safety{};
  // The planner's push model (its parameters and solver settings): each push's outcome is
  // predicted with it and compared with the next observation. Unset: nothing is predicted.
  std::optional<models::PushParams> push_params;
  models::PushModelConfig push_model{};
};

struct MissionAction {
  bool grasp = false;
  models::Push push;      // W
  models::Grasp planned;  // W, for a grasp
  double decision_ms = 0.0;
  std::int64_t iterations = 0, model_calls = 0;  // the planner's (PlanStats)
  std::int64_t observed_ns = 0;                  // capture time of the frame it was decided on (controller clock)
  std::int64_t done_ns = 0;                      // when its motion finished (controller clock)
  bool discarded = false;                        // the plan came back later than budget + 5 ms; the fallback ran
  std::string refused;                           // the safety check's verdict on the planned motion, when it refused it
  bool held = false;                             // a grasp that holds the target
  // A push's predicted outcome, per object of the world it was decided on, checked against the
  // next observation (the next decision's, or one more after the last action). Empty without
  // MissionConfig::push_params; unchecked when the push did not finish or no fresh frame came.
  PushPrediction prediction;
};

struct MissionResult {
  bool success = false;
  // "success", "max_actions", "target_not_found", "target_left_workspace", "setpoint_refused: ...", "safety_refused:
  // ...", "perception_stale: ...", "fault: ...", "timeout: ..."
  std::string reason;
  int actions = 0, pushes = 0, grasp_attempts = 0, grasp_successes = 0;
  int discarded_plans = 0, fallbacks_used = 0;  // late plans, and those replaced by the fallback push
  int starved_plans = 0;       // pushes from a starved search (rt::kStarvedIterations), the fallback run instead
  int safety_refusals = 0;     // decisions whose motion the safety check refused (SafetyChecker)
  int stale_observations = 0;  // frames older than the motion's end, or without the target (held)
  int recoveries = 0;
  std::vector<std::string> faults;  // each fault recovered from, as reason says it
  std::vector<MissionAction> log;
};

// Called on the mission thread with one line per decision, action and outcome (printing, logs).
using MissionLog = std::function<void(const std::string& line)>;
// Called on the mission thread with each decision that passed the safety check, before its
// motion is sent (pictures, records): the observation it was made on, the plan, its number from 1.
using DecisionHook = std::function<void(const Observation& seen, const anytime_mcts::Plan& plan, int action)>;

class Mission {
 public:
  Mission(const MissionConfig& config, Clock& clock, SpscQueue<ControlCommand>& commands,
          TripleBuffer<RobotState>& state, Observer& observer, anytime_mcts::PushPlanner& planner);

  // Runs the whole task; blocks until it ends. Prints nothing: the result says what happened.
  MissionResult Run();
  // Lockstep (VirtualClock's protocol): the clock the cycle holds at its events. It must be held
  // when Run starts, and Run returns with it held; release it before stopping the cycle thread.
  void SetLockstepClock(VirtualClock* clock) { lockstep_ = clock; }
  void SetLog(MissionLog log) { log_ = std::move(log); }
  // Set: after bring-up the arm holds, enabled, until `*go` reads true (an operator's go), so a
  // start or a restart never resumes motion by itself. Polled every 20 ms on the wall clock; an
  // e-stop or a device fault while holding ends the mission. Null: go on at once.
  void SetOperatorGo(const std::atomic<bool>* go) { go_ = go; }
  void SetDecisionHook(DecisionHook hook) { decision_hook_ = std::move(hook); }
  // Data age at each decision, and with a trace the mission's phases (rt/controller_profile.hpp);
  // must outlive Run.
  void SetProfile(ControllerProfile* profile) { profile_ = profile; }
  // The arm's kinematics and limits, to run each decision's motion through a motion generator
  // before it is sent (reachability, joint limits, singularities, the tool box); must outlive
  // the mission; with it the safety check follows the arm's links and the gripper along the whole
  // motion (SafetyChecker::CheckArm). Without it only the gripper's sweep of the push or the
  // grasp is checked.
  void SetMotionModel(const drivers::Ur5eKinematics* kinematics, const drivers::MotionLimits& limits, double period_s,
                      const ToolBox& tool_box) {
    kinematics_ = kinematics;
    limits_ = limits;
    period_s_ = period_s;
    tool_box_ = tool_box;
  }

  // The motion of one decision, in the arm's base frame (public for tests and pictures).
  ControlCommand PushCommand(const models::Push& push_W, std::uint64_t id) const;
  ControlCommand GraspCommand(const models::Grasp& grasp_W, std::uint64_t id) const;
  ControlCommand HomeCommand(std::uint64_t id) const;    // bring-up: a joint move from anywhere
  ControlCommand ReturnCommand(std::uint64_t id) const;  // after an action: straight lines home

 private:
  enum class Wait : std::uint8_t { kDone, kRefused, kMotionError, kFault, kTimeout };
  enum class Step : std::uint8_t { kDone, kRecovered, kEnd };
  // Execute, and after a device fault recover (kRecover, re-enable, home) while recoveries last.
  Step Act(const ControlCommand& command, MissionResult* result, const char* phase_name = "motion");
  bool BringUp(MissionResult* result);
  bool HoldForGo(MissionResult* result);
  // The first frame taken at or after `after_ns` that shows the target (false: none came).
  bool ObserveFresh(std::int64_t after_ns, Observation* seen, MissionResult* result);
  void Predict(const Observation& seen, MissionAction* action);
  // The pending push's prediction against `seen`, when that frame is fresh (taken at or after
  // `after_ns`); logs the outcome.
  void VerifyPrediction(const Observation& seen, std::int64_t after_ns, MissionResult* result);
  anytime_mcts::Plan Decide(const models::PlanarWorld& world, MissionAction* action, MissionResult* result);
  // The safety check of a decision's motion; a refused push gives way to the fallback push when
  // that one passes. False: nothing safe to run (result->reason says what hit what).
  bool MakeSafe(const models::PlanarWorld& world, anytime_mcts::Plan* plan, MissionAction* action,
                MissionResult* result);
  // A primitive and the segment the safety check names it by; gripper_free: the gripper, too,
  // touches nothing there.
  struct Leg {
    drivers::Primitive primitive;
    const char* segment;
    bool gripper_free;
  };
  static ControlCommand Motion(std::uint64_t id, const std::vector<Leg>& legs);
  std::vector<Leg> PushLegs(const models::Push& push_W) const;
  std::vector<Leg> GraspLegs(const models::Grasp& grasp_W) const;
  std::vector<Leg> ReturnLegs() const;
  static Leg LetGo();
  // Steps a motion generator through `legs` from the current set point, as the cycle will: why
  // the motion would fail ("" when it would not); every set point goes on `path`. Needs the
  // motion model.
  std::string DryRun(const std::vector<Leg>& legs, ArmPath* path) const;
  // The gripper's sweep of a push or a grasp, then (with the motion model) the dry run of it and
  // of the way home, and the arm along them: "" when safe, else what and where.
  std::string Check(const models::PlanarWorld& world, const anytime_mcts::Plan& plan) const;
  Wait Execute(const ControlCommand& command, MissionResult* result);
  void Send(const ControlCommand& command);
  // Until `done(state)` holds (true) or the timeout passes on the clock (false).
  template <class Done>
  bool Await(Done done, std::int64_t timeout_ns);
  Eigen::Vector2d ToBase(const models::Vec2& p_W) const;
  Eigen::Isometry3d X_WB() const;  // the arm's base in the world (heights: both on the table)
  double YawToBase(double yaw_W) const;

  MissionConfig config_;
  Clock& clock_;
  SpscQueue<ControlCommand>& commands_;
  TripleBuffer<RobotState>& state_;
  Observer& observer_;
  anytime_mcts::PushPlanner& planner_;
  VirtualClock* lockstep_ = nullptr;
  SafetyChecker safety_;
  const drivers::Ur5eKinematics* kinematics_ = nullptr;
  drivers::MotionLimits limits_{};
  double period_s_ = 0.004;
  ToolBox tool_box_{};
  MissionLog log_;
  const std::atomic<bool>* go_ = nullptr;
  DecisionHook decision_hook_;
  ControllerProfile* profile_ = nullptr;
  std::uint64_t next_id_ = 1;
  std::unique_ptr<models::PushModel> model_;  // from MissionConfig::push_params, or null
  int pending_ = -1;                          // the log entry whose prediction awaits a fresh frame, or -1
};

}  // namespace foresight::rt
