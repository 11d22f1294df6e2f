#include "foresight/rt/mission.hpp"

#include "foresight/rt/decision.hpp"

#include <chrono>
#include <cmath>
#include <cstdio>
#include <thread>

namespace foresight::rt {
namespace {

// A span on the mission's trace track, when the controller keeps a trace.
class Phase {
 public:
  Phase(ControllerProfile* profile, const char* name)
      : ring_(profile != nullptr ? profile->mission_ring.get() : nullptr), name_(name), start_ns_(TraceNowNs()) {}
  ~Phase() {
    if (ring_ != nullptr) ring_->Complete(name_, start_ns_, TraceNowNs() - start_ns_);
  }
  Phase(const Phase&) = delete;
  Phase& operator=(const Phase&) = delete;

 private:
  TraceRing* ring_;
  const char* name_;
  std::int64_t start_ns_;
};

using drivers::LifecycleState;
using drivers::Primitive;

ControlCommand Lifecycle(ControlCommand::Kind kind) {
  ControlCommand c;
  c.kind = kind;
  return c;
}

// "fault: wrist_2 emergency (code 0x8611)": which device stopped the arm, and why.
std::string DescribeFault(const RobotState& s, const std::vector<std::string>& names) {
  if (s.estop_latched) return "fault: e-stop";
  if (s.fault.reason == drivers::FaultReason::kNone) return "fault: the arm stopped";
  const int n = s.fault.node;
  // Node -1: the arm as a whole (a set point jump: code is the joint), or the bus.
  const bool arm =
      s.fault.reason == drivers::FaultReason::kSetPointJump || s.fault.reason == drivers::FaultReason::kDependency;
  const std::string device = n >= 0 && n < static_cast<int>(names.size()) ? names[static_cast<std::size_t>(n)]
                             : n >= 0                                     ? "node " + std::to_string(n)
                             : arm                                        ? std::string("the arm")
                                                                          : std::string("the bus");
  char code[24];
  std::snprintf(code, sizeof code, " (code 0x%x)", static_cast<unsigned>(s.fault.code));
  return "fault: " + device + " " + drivers::FaultReasonName(s.fault.reason) + code;
}

std::string DescribeDecision(int index, const anytime_mcts::Plan& plan, const MissionAction& a) {
  char line[256];
  if (plan.kind == anytime_mcts::Plan::Kind::kGraspNow) {
    std::snprintf(line, sizeof line,
                  "action %d: grasp at (%.3f, %.3f) m, yaw %.1f deg, opening %.1f mm, score %.2f "
                  "(decided in %.1f ms, %lld iterations)",
                  index, plan.grasp.pose_W.x_m, plan.grasp.pose_W.y_m, plan.grasp.pose_W.yaw_rad * 180.0 / models::kPi,
                  1000.0 * plan.grasp.opening_m, plan.grasp.score, a.decision_ms, static_cast<long long>(a.iterations));
  } else {
    const models::Push& p = plan.pushes[0];
    std::snprintf(line, sizeof line,
                  "action %d: push from (%.3f, %.3f) m at %.1f deg for %.3f m "
                  "(decided in %.1f ms, %lld iterations)",
                  index, p.start_W.x(), p.start_W.y(), p.direction_rad * 180.0 / models::kPi, p.length_m, a.decision_ms,
                  static_cast<long long>(a.iterations));
  }
  return line;
}

// "  prediction: 3 object(s) moved, mean error 4.2 mm / 2.1 deg, worst object 5: 9.8 mm".
std::string DescribePrediction(const PushPrediction& p) {
  const PredictionSummary s = SummarizePrediction(p);
  if (s.moved == 0) return "  prediction: nothing moved, as predicted";
  char line[192];
  if (s.unobserved == s.moved) {
    std::snprintf(line, sizeof line, "  prediction: %d object(s) moved, none of them observed", s.moved);
    return line;
  }
  std::snprintf(line, sizeof line,
                "  prediction: %d object(s) moved, mean error %.1f mm / %.1f deg, worst object %d: %.1f mm", s.moved,
                1000.0 * s.mean_error_m, s.mean_error_rad * 180.0 / models::kPi, s.worst_id, 1000.0 * s.worst_error_m);
  std::string text = line;
  if (s.unobserved > 0) text += ", " + std::to_string(s.unobserved) + " not observed";
  return text;
}

std::int64_t NowNs(Clock& clock) { return clock.Now().time_since_epoch().count(); }

}  // namespace

Mission::Mission(const MissionConfig& config, Clock& clock, SpscQueue<ControlCommand>& commands,
                 TripleBuffer<RobotState>& state, Observer& observer, anytime_mcts::PushPlanner& planner)
    : config_(config),
      clock_(clock),
      commands_(commands),
      state_(state),
      observer_(observer),
      planner_(planner),
      safety_(config.safety) {
  if (config_.push_params) {
    model_ = std::make_unique<models::PushModel>(models::PlanarScene{}, *config_.push_params, models::PusherGeometry{},
                                                 config_.push_model);
  }
}

Eigen::Vector2d Mission::ToBase(const models::Vec2& p_W) const {
  const double c = std::cos(config_.yaw_BW_rad), s = std::sin(config_.yaw_BW_rad);
  return config_.p_BW_m + Eigen::Vector2d(c * p_W.x() - s * p_W.y(), s * p_W.x() + c * p_W.y());
}

double Mission::YawToBase(double yaw_W) const { return models::WrapAngle(yaw_W + config_.yaw_BW_rad); }

// From home: turn the closing axis to `yaw` in place (the last wrist only), go down to the safe
// height, then straight across to above (x, y). Every move of the tool is a straight line the
// safety check and the tool box can judge; a joint-space move across the scene is not.
Primitive TurnAtHome(const MissionConfig& c, double yaw_B) {
  return Primitive::MoveAbove(c.home_B_m.x(), c.home_B_m.y(), c.home_B_m.z(), yaw_B);
}

ControlCommand Mission::Motion(std::uint64_t id, const std::vector<Leg>& legs) {
  ControlCommand c;
  c.kind = ControlCommand::Kind::kMotion;
  c.id = id;
  for (const Leg& leg : legs) c.primitives[static_cast<std::size_t>(c.count++)] = leg.primitive;
  return c;
}

// The legs of each motion, named as the safety check's verdicts name them. The gripper touches
// nothing at home and at the safe height (checked along the dry run); the push's and the
// grasp's own legs are CheckPush's and CheckGrasp's.
std::vector<Mission::Leg> Mission::PushLegs(const models::Push& push) const {
  const Eigen::Vector2d start = ToBase(push.start_W);
  const Eigen::Vector2d end = ToBase(push.start_W + push.length_m * push.Direction());
  return {{Primitive::CloseGripper(config_.grasp_force_n), "close at home", true},
          {TurnAtHome(config_, YawToBase(push.direction_rad)), "turn at home", true},
          {Primitive::Descend(config_.safe_height_m), "down to the safe height", true},
          {Primitive::PushLine(start.x(), start.y(), config_.travel_speed_m_s), "travel", true},
          {Primitive::Descend(push.height_m), "push descent", false},
          {Primitive::PushLine(end.x(), end.y(), config_.push_speed_m_s), "push line", false},
          {Primitive::Lift(config_.safe_height_m), "push lift", false}};
}

std::vector<Mission::Leg> Mission::GraspLegs(const models::Grasp& grasp) const {
  const Eigen::Vector2d c = ToBase(grasp.pose_W.Translation());
  return {{Primitive::OpenGripper(1000.0 * grasp.opening_m), "open at home", true},
          {TurnAtHome(config_, YawToBase(grasp.pose_W.yaw_rad)), "turn at home", true},
          {Primitive::Descend(config_.safe_height_m), "down to the safe height", true},
          {Primitive::PushLine(c.x(), c.y(), config_.travel_speed_m_s), "travel", true},
          {Primitive::Descend(config_.grasp_height_m), "grasp descent", false},
          {Primitive::CloseGripper(config_.grasp_force_n), "grasp", false},
          {Primitive::Lift(config_.safe_height_m), "grasp lift", false}};
}

std::vector<Mission::Leg> Mission::ReturnLegs() const {
  const Eigen::Vector3d& h = config_.home_B_m;
  return {{Primitive::Lift(config_.safe_height_m), "lift", false},
          {Primitive::PushLine(h.x(), h.y(), config_.travel_speed_m_s), "return", true},
          {Primitive::Lift(h.z()), "up to home", true},
          {TurnAtHome(config_, config_.home_yaw_rad), "turn at home", true}};
}

// After a grasp that missed: let go of whatever the fingers hold, where they are.
Mission::Leg Mission::LetGo() { return {Primitive::OpenGripper(85.0), "let go", false}; }

ControlCommand Mission::PushCommand(const models::Push& push, std::uint64_t id) const {
  return Motion(id, PushLegs(push));
}

ControlCommand Mission::GraspCommand(const models::Grasp& grasp, std::uint64_t id) const {
  return Motion(id, GraspLegs(grasp));
}

ControlCommand Mission::ReturnCommand(std::uint64_t id) const { return Motion(id, ReturnLegs()); }

ControlCommand Mission::HomeCommand(std::uint64_t id) const {
  const Eigen::Vector3d& h = config_.home_B_m;
  return Motion(id, {{Primitive::MoveAbove(h.x(), h.y(), h.z(), config_.home_yaw_rad), "home", false}});
}

void Mission::Send(const ControlCommand& command) {
  // The queue is short and the cycle drains it every period: wait for room rather than drop.
  while (!commands_.TryPush(command)) std::this_thread::yield();
  // Lockstep: the command is queued, so time may go on; the cycle holds it again at its next event.
  if (lockstep_ != nullptr) lockstep_->Hold(false);
}

template <class Done>
bool Mission::Await(Done done, std::int64_t timeout_ns) {
  const TimePoint deadline = clock_.Now() + Nanoseconds(timeout_ns);
  for (;;) {
    // Lockstep: judge the state only where the cycle stopped time, and let time go on otherwise.
    if (lockstep_ == nullptr || lockstep_->held()) {
      if (done(state_.Read())) return true;
      if (lockstep_ != nullptr) lockstep_->Hold(false);
    }
    if (clock_.Now() > deadline) return false;
    std::this_thread::yield();
  }
}

Mission::Wait Mission::Execute(const ControlCommand& command, MissionResult* result) {
  Send(command);
  Wait outcome = Wait::kTimeout;
  const bool ended = Await(
      [&](const RobotState& s) {
        if (s.arm_stopped || s.fault.reason != drivers::FaultReason::kNone || s.estop_latched) {
          result->reason = DescribeFault(s, config_.node_names);
          outcome = Wait::kFault;
        } else if (s.setpoint_refused) {
          result->reason = s.refused_joint < 0
                               ? "setpoint_refused: the tool would leave its box"
                               : "setpoint_refused: joint " + std::to_string(s.refused_joint) + " past its limit";
          outcome = Wait::kRefused;
        } else if (s.motion_error != drivers::MotionError::kNone) {
          result->reason =
              s.motion_error == drivers::MotionError::kUnreachable ? "fault: a motion target is out of reach"
              : s.motion_error == drivers::MotionError::kSingular  ? "fault: a motion line passes a singularity"
                                                                   : "fault: a motion breaks a joint limit";
          outcome = Wait::kMotionError;
        } else if (s.command_done == command.id) {
          outcome = Wait::kDone;
        } else {
          return false;
        }
        return true;
      },
      config_.step_timeout_ns);
  if (!ended) result->reason = "timeout: motion " + std::to_string(command.id) + " did not finish";
  return ended ? outcome : Wait::kTimeout;
}

bool Mission::BringUp(MissionResult* result) {
  auto wait_for = [&](LifecycleState wanted, const char* what) {
    bool failed = false;
    const bool ended = Await(
        [&](const RobotState& s) {
          failed = s.arm == LifecycleState::kError || s.gripper_state == LifecycleState::kError;
          return failed || (s.arm == wanted && s.gripper_state == wanted);
        },
        config_.step_timeout_ns);
    if (ended && !failed) return true;
    result->reason = std::string(failed ? "fault: the drives failed to " : "timeout: the drives did not ") + what;
    return false;
  };
  Send(Lifecycle(ControlCommand::Kind::kConfigure));
  if (!wait_for(LifecycleState::kInactive, "configure")) return false;
  Send(Lifecycle(ControlCommand::Kind::kActivate));
  if (!wait_for(LifecycleState::kActive, "activate")) return false;
  if (!HoldForGo(result)) return false;
  return Execute(HomeCommand(next_id_++), result) == Wait::kDone;
}

bool Mission::HoldForGo(MissionResult* result) {
  if (go_ == nullptr) return true;
  if (log_) log_("holding: drives enabled, waiting for the operator's go");
  while (!go_->load(std::memory_order_acquire)) {
    const RobotState s = state_.Read();
    if (s.arm_stopped || s.fault.reason != drivers::FaultReason::kNone || s.estop_latched) {
      result->reason = DescribeFault(s, config_.node_names);
      return false;
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
  }
  if (log_) log_("operator's go: moving home");
  return true;
}

bool Mission::ObserveFresh(std::int64_t after_ns, Observation* seen, MissionResult* result) {
  // A frame from before the motion ended, or one without the target: hold (no command goes
  // out), say so, and look again, up to observe_attempts frames.
  for (int attempt = 1; attempt <= config_.observe_attempts; ++attempt) {
    *seen = observer_.Observe(after_ns);
    const int target = seen->world.scene.target;
    const bool stale = seen->capture_ns < after_ns;
    const bool found = seen->target_found && target >= 0 && target < seen->world.state.num_objects;
    if (!stale && found) return true;
    ++result->stale_observations;
    const char* why = stale ? "perception_stale: no frame taken after the motion ended" : "target_not_found";
    if (log_) log_(std::string("  holding: ") + why + (seen->problem.empty() ? "" : " (" + seen->problem + ")"));
    if (attempt == config_.observe_attempts) result->reason = why;
  }
  return false;
}

void Mission::Predict(const Observation& seen, MissionAction* action) {
  if (model_ == nullptr) return;
  model_->Reset(seen.world.scene);
  action->prediction = PredictPush(*model_, seen, action->push);
}

void Mission::VerifyPrediction(const Observation& seen, std::int64_t after_ns, MissionResult* result) {
  if (pending_ < 0 || seen.capture_ns < after_ns) return;
  PushPrediction& p = result->log[static_cast<std::size_t>(pending_)].prediction;
  CheckPrediction(seen, model_->config(), &p);
  pending_ = -1;
  if (log_) log_(DescribePrediction(p));
}

anytime_mcts::Plan Mission::Decide(const models::PlanarWorld& world, MissionAction* action, MissionResult* result) {
  const Phase phase(profile_, "decide");
  const Decision d = rt::Decide(planner_, world, config_.budget);
  if (profile_ != nullptr) profile_->data_age.Record(NowNs(clock_) - action->observed_ns);
  action->decision_ms = d.decision_ms;
  action->iterations = d.plan.stats.iterations;
  action->model_calls = d.plan.stats.model_calls;
  action->discarded = d.discarded;
  result->discarded_plans += d.discarded ? 1 : 0;
  result->fallbacks_used += d.fallback_used ? 1 : 0;
  result->starved_plans += d.starved ? 1 : 0;
  if (d.starved && log_) {
    log_("  planner starved (" + std::to_string(d.plan.stats.iterations) + " iterations in " +
         std::to_string(d.decision_ms) +
         " ms): " + (d.fallback_used ? "the heuristic push instead" : "no heuristic push to fall back on"));
  }
  return d.plan;
}

std::string Mission::DryRun(const std::vector<Leg>& legs, ArmPath* path) const {
  drivers::MotionGenerator g(*kinematics_, limits_, period_s_);
  drivers::JointVector q = state_.Front().q_command_rad;
  g.Reset(q);
  // The gripper's opening is unknown until the motion sets it: the widest.
  double opening_m = 0.085;
  path->samples.push_back({q, 0, opening_m});
  const int max_steps = static_cast<int>(1e-9 * static_cast<double>(config_.step_timeout_ns) / period_s_);
  int steps = 0;
  // One leg at a time, so that each set point is known by its segment (the same set points as
  // with all of them queued: the next starts on the cycle after one ends either way).
  for (const Leg& leg : legs) {
    const int segment = static_cast<int>(path->segments.size());
    path->segments.push_back({leg.segment, leg.gripper_free});
    g.Enqueue(leg.primitive);
    do {
      if (++steps > max_steps) return "motion: does not finish within the step timeout";
      const drivers::MotionOutput out = g.Step(false);
      if (g.error() == drivers::MotionError::kUnreachable) return "motion: a target is out of reach";
      if (g.error() == drivers::MotionError::kSingular) return "motion: a line passes a singularity";
      if (g.error() == drivers::MotionError::kJointLimit) return "motion: a joint would pass its limit";
      const SetpointCheck check = CheckSetpoint(*kinematics_, tool_box_, q, out.q_rad);
      if (check.refused)
        return check.joint >= 0 ? "motion: a joint would pass its limit" : "motion: the tool would leave its box";
      if (out.gripper_command) opening_m = out.closing ? 0.0 : 1e-3 * out.opening_mm;
      q = out.q_rad;
      path->samples.push_back({q, segment, opening_m});
    } while (!g.idle());
  }
  return "";
}

Eigen::Isometry3d Mission::X_WB() const {
  const Eigen::Isometry3d X_BW = Eigen::Translation3d(config_.p_BW_m.x(), config_.p_BW_m.y(), 0.0) *
                                 Eigen::AngleAxisd(config_.yaw_BW_rad, Eigen::Vector3d::UnitZ());
  return X_BW.inverse();
}

std::string Mission::Check(const models::PlanarWorld& world, const anytime_mcts::Plan& plan) const {
  const bool grasp = plan.kind == anytime_mcts::Plan::Kind::kGraspNow;
  // A push's pads may touch only what the push model moves (when the mission has the model).
  models::PlanarState predicted;
  if (!grasp && model_ != nullptr) {
    model_->Reset(world.scene);
    model_->Predict(world.state, plan.pushes[0], &predicted);
  }
  const SafetyVerdict verdict =
      grasp ? safety_.CheckGrasp(world, plan.grasp, config_.safe_height_m, config_.grasp_height_m)
            : safety_.CheckPush(world, plan.pushes[0], config_.safe_height_m, model_ != nullptr ? &predicted : nullptr);
  if (!verdict.safe) return verdict.Describe();
  if (kinematics_ == nullptr) return "";
  // The action, then the way home after it (after a grasp, as when it missed), as they will run.
  std::vector<Leg> legs = grasp ? GraspLegs(plan.grasp) : PushLegs(plan.pushes[0]);
  if (grasp) legs.push_back(LetGo());
  for (const Leg& leg : ReturnLegs()) legs.push_back(leg);
  ArmPath path;
  if (std::string failed = DryRun(legs, &path); !failed.empty()) return failed;
  const SafetyVerdict arm = safety_.CheckArm(world, *kinematics_, X_WB(), path);
  return arm.safe ? "" : arm.Describe();
}

bool Mission::MakeSafe(const models::PlanarWorld& world, anytime_mcts::Plan* plan, MissionAction* action,
                       MissionResult* result) {
  const std::string refused = Check(world, *plan);
  if (refused.empty()) return true;
  ++result->safety_refusals;
  action->refused = refused;
  if (log_) log_("  refused: " + refused);
  // The next best first pushes the planner rated, then its heuristic fallback: the first that
  // passes the checks runs instead (a refused push is never run).
  if (plan->kind == anytime_mcts::Plan::Kind::kPush) {
    for (int a = 0; a <= plan->num_alternatives; ++a) {
      anytime_mcts::Plan instead = *plan;
      if (a < plan->num_alternatives) {
        instead.pushes[0] = plan->alternatives[static_cast<std::size_t>(a)];
        instead.num_pushes = 1;
      } else if (!UseFallback(&instead)) {
        break;
      }
      if (!Check(world, instead).empty()) continue;
      *plan = instead;
      if (log_)
        log_(a < plan->num_alternatives
                 ? "  running the next best push instead (alternative " + std::to_string(a + 1) + ")"
                 : std::string("  running the fallback push instead"));
      return true;
    }
  }
  result->reason = "safety_refused: " + refused;
  return false;
}

Mission::Step Mission::Act(const ControlCommand& command, MissionResult* result, const char* phase_name) {
  const Phase phase(profile_, phase_name);
  const Wait done = Execute(command, result);
  if (done == Wait::kDone) return Step::kDone;
  // A device fault (not an e-stop, which waits for the operator): recover, go home, look again.
  const RobotState& s = state_.Read();
  // An encoder that cannot be trusted is not recovered from: the arm holds for an operator.
  const bool encoder = s.fault.reason == drivers::FaultReason::kEncoderFault;
  if (done != Wait::kFault || s.estop_latched || encoder || result->recoveries >= config_.max_recoveries)
    return Step::kEnd;
  result->faults.push_back(result->reason);
  if (profile_ != nullptr && profile_->mission_ring) profile_->mission_ring->Instant("fault");
  if (log_) log_("  " + result->reason + "; recovering");
  ++result->recoveries;
  // The fault may still be there (a bus still off, a drive still silent): ask again every
  // recovery_retry_ns until the devices are back or the step's time is up.
  const TimePoint give_up = clock_.Now() + Nanoseconds(config_.step_timeout_ns);
  bool back = false;
  while (!back && clock_.Now() < give_up) {
    Send(Lifecycle(ControlCommand::Kind::kRecover));
    back = Await(
        [](const RobotState& st) {
          return st.arm == LifecycleState::kActive && st.gripper_state == LifecycleState::kActive && !st.arm_stopped &&
                 st.fault.reason == drivers::FaultReason::kNone;
        },
        config_.recovery_retry_ns);
  }
  if (!back) {
    result->reason += "; recovery failed";
    return Step::kEnd;
  }
  result->reason = "max_actions";
  return Execute(ReturnCommand(next_id_++), result) == Wait::kDone ? Step::kRecovered : Step::kEnd;
}

MissionResult Mission::Run() {
  MissionResult r;
  pending_ = -1;
  if (!BringUp(&r)) return r;
  r.reason = "max_actions";
  while (r.actions < config_.max_actions) {
    // In lockstep the world waits while the controller looks and decides, as the arm would.
    // The last push's prediction is checked on the first look at what came of it.
    Observation seen;
    const std::int64_t after_ns = NowNs(clock_);
    bool usable = false;
    {
      const Phase phase(profile_, "observe");
      usable = ObserveFresh(after_ns, &seen, &r);
    }
    VerifyPrediction(seen, after_ns, &r);
    if (!usable) break;
    const int target = seen.world.scene.target;
    if (!seen.world.scene.workspace.Contains(seen.world.state.pose(target).Translation())) {
      r.reason = "target_left_workspace";
      break;
    }
    MissionAction action;
    action.observed_ns = seen.capture_ns;
    anytime_mcts::Plan plan = Decide(seen.world, &action, &r);
    if (!MakeSafe(seen.world, &plan, &action, &r)) break;  // nothing ran: not an action
    ++r.actions;
    if (log_) log_(DescribeDecision(r.actions, plan, action));
    if (decision_hook_) decision_hook_(seen, plan, r.actions);
    if (plan.kind == anytime_mcts::Plan::Kind::kGraspNow) {
      action.grasp = true;
      action.planned = plan.grasp;
      ++r.grasp_attempts;
      // Grasp and lift, then look whether the target came along (the arm holds still meanwhile).
      ControlCommand grasp = GraspCommand(plan.grasp, next_id_++);
      grasp.observed_ns = seen.capture_ns;
      const Step done = Act(grasp, &r, "grasp");
      action.done_ns = NowNs(clock_);
      if (done == Step::kDone) action.held = observer_.Observe(action.done_ns).target_held;
      r.log.push_back(action);
      if (done == Step::kEnd) return r;
      if (done == Step::kRecovered) continue;
      if (log_)
        log_(std::string("  grasp ") +
             (action.held ? "holds the target" : "missed: the target is not between the fingers"));
      if (action.held) {
        ++r.grasp_successes;
        r.success = true;
        r.reason = "success";
        break;
      }
      // Let go of whatever the fingers hold where they are, then go home and look again.
      const Step released = Act(Motion(next_id_++, {LetGo()}), &r, "let go");
      if (released == Step::kEnd) return r;
      if (released == Step::kRecovered) continue;
    } else {
      action.push = plan.pushes[0];
      Predict(seen, &action);
      ++r.pushes;
      ControlCommand push = PushCommand(plan.pushes[0], next_id_++);
      push.observed_ns = seen.capture_ns;
      const Step done = Act(push, &r, "push");
      action.done_ns = NowNs(clock_);
      r.log.push_back(action);
      if (done == Step::kEnd) return r;
      if (done == Step::kRecovered) continue;
      if (model_ != nullptr) pending_ = static_cast<int>(r.log.size()) - 1;  // finished: check it next
    }
    if (Act(ReturnCommand(next_id_++), &r, "return") == Step::kEnd) return r;
  }
  // The action cap ended the mission after a push: one more frame to check what it did.
  if (pending_ >= 0) {
    const std::int64_t after_ns = NowNs(clock_);
    VerifyPrediction(observer_.Observe(after_ns), after_ns, &r);
  }
  return r;
}

}  // namespace foresight::rt
