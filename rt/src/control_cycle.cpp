#include "foresight/rt/control_cycle.hpp"

#include <chrono>
#include <cmath>

namespace foresight::rt {
namespace {

std::int64_t SteadyNowNs() { return std::chrono::steady_clock::now().time_since_epoch().count(); }

}  // namespace

ControlCycle::ControlCycle(drivers::RobotHardware& hardware, drivers::MotionGenerator& motion,
                           const drivers::Ur5eKinematics& kinematics, SpscQueue<ControlCommand>& commands,
                           TripleBuffer<RobotState>& state, const ControlConfig& config, LockstepPlant* plant)
    : hardware_(hardware),
      motion_(motion),
      kinematics_(kinematics),
      commands_(commands),
      state_(state),
      config_(config),
      plant_(plant) {}

SetpointCheck CheckSetpoint(const drivers::Ur5eKinematics& kinematics, const ToolBox& box,
                            const drivers::JointVector& held, const drivers::JointVector& next) {
  SetpointCheck c;
  for (int j = 0; j < drivers::kArmJoints; ++j) {
    if (next[j] < kinematics.min_position_rad()[j] || next[j] > kinematics.max_position_rad()[j]) c.joint = j;
  }
  const bool leaves_box =
      box.Contains(kinematics.Forward(held).translation()) && !box.Contains(kinematics.Forward(next).translation());
  c.refused = c.joint >= 0 || leaves_box;
  return c;
}

void ControlCycle::Cycle(const CycleTiming& timing) {
  const std::int64_t now_ns = timing.scheduled.time_since_epoch().count();
  // The work itself on the wall clock, whatever clock schedules the cycle (lockstep included).
  const std::int64_t work_start_ns = SteadyNowNs();
  const std::uint64_t rx_before = transport_ != nullptr ? transport_->frames_received() : 0;
  hardware_.Read(now_ns);
  if ((estop_request_.exchange(false, std::memory_order_relaxed) || hardware_.TakeEStopFrame()) && !estop_latched_) {
    // CiA 402 quick stop on every drive, in this cycle's Write.
    estop_latched_ = true;
    hardware_.QuickStop(true);
  }
  TakeCommands(now_ns);
  if (recovering_) FinishRecovery();
  Update();
  hardware_.Write();
  if (profile_ != nullptr) Measure(timing, work_start_ns, SteadyNowNs(), rx_before);
  Publish(timing);
  if (plant_ != nullptr) plant_->AdvanceTo(now_ns + std::llround(hardware_.cycle_period_s() * 1e9));
  // Held only once this cycle's work, the plant's included, is done: what the mission does
  // while held cannot race with it.
  if (hold_) lockstep_->Hold(true);
}

bool ControlCycle::MissionEvent(const RobotState& a, const RobotState& b) {
  return a.command_done != b.command_done || a.arm != b.arm || a.gripper_state != b.gripper_state ||
         a.arm_stopped != b.arm_stopped || a.estop_latched != b.estop_latched ||
         a.setpoint_refused != b.setpoint_refused || a.motion_error != b.motion_error ||
         a.fault.reason != b.fault.reason;
}

void ControlCycle::TakeCommands(std::int64_t now_ns) {
  ControlCommand c;
  while (commands_.TryPop(&c)) {
    switch (c.kind) {
      case ControlCommand::Kind::kConfigure:
        hardware_.Configure(now_ns);
        break;
      case ControlCommand::Kind::kActivate:
        hardware_.Activate();
        break;
      case ControlCommand::Kind::kRecover:
        hardware_.Recover(now_ns);
        recovering_ = true;
        break;
      case ControlCommand::Kind::kHold:
        motion_.Reset(motion_.setpoint_rad());
        setpoint_refused_ = false;
        done_id_ = pending_id_;
        break;
      case ControlCommand::Kind::kResetEStop:
        if (estop_latched_) {
          // The drives walk back to Operation Enabled; motion resumes from where they stopped.
          hardware_.QuickStop(false);
          motion_.Reset(hardware_.arm_positions_rad());
        }
        estop_latched_ = false;
        break;
      case ControlCommand::Kind::kMotion: {
        // A command that does not fit whole is refused whole: no half-executed action.
        bool fits = !estop_latched_ && !setpoint_refused_;
        for (int i = 0; fits && i < c.count; ++i) fits = motion_.Enqueue(c.primitives[static_cast<std::size_t>(i)]);
        if (fits) {
          pending_id_ = c.id;
          motion_observed_ns_ = c.observed_ns;
        } else {
          motion_.Reset(motion_.setpoint_rad());
          ++dropped_;
        }
        break;
      }
    }
  }
}

void ControlCycle::FinishRecovery() {
  // After kRecover: once every device that was reconfigured is inactive again, enable them (the
  // healthy ones never stopped being active), so the arm runs again.
  for (int i = 0; i < hardware_.num_nodes(); ++i) {
    const drivers::LifecycleState s = hardware_.node_state(i);
    if (s == drivers::LifecycleState::kConfiguring || s == drivers::LifecycleState::kUnconfigured) return;
  }
  hardware_.Activate();
  recovering_ = false;
}

void ControlCycle::Update() {
  const bool active = hardware_.arm_state() == drivers::LifecycleState::kActive && !hardware_.arm_stopped();
  // On activation (and after any stop) motion starts from where the joints are.
  if (active && !was_active_) motion_.Reset(hardware_.arm_positions_rad());
  was_active_ = active;
  if (!active) return;
  if (estop_latched_) {
    // Hold the last set point; queued motion is dropped.
    motion_.Reset(motion_.setpoint_rad());
    hardware_.SetArmTargets(motion_.setpoint_rad());
    return;
  }
  const drivers::JointVector held = motion_.setpoint_rad();
  drivers::MotionOutput out = setpoint_refused_ ? drivers::MotionOutput{held, drivers::MotionStatus::kIdle}
                                                : motion_.Step(hardware_.gripper_status().moving);
  const SetpointCheck check = CheckSetpoint(kinematics_, config_.tool_box, held, out.q_rad);
  if (!setpoint_refused_ && check.refused) {
    setpoint_refused_ = true;
    refused_joint_ = check.joint;
    motion_.Reset(held);
    out.q_rad = held;
    out.gripper_command = false;
  }
  hardware_.SetArmTargets(out.q_rad);
  if (out.gripper_command) {
    hardware_.CommandGripper(out.opening_mm, out.closing ? out.force_n : config_.gripper_force_n);
  }
  if (motion_.idle() && out.status == drivers::MotionStatus::kIdle) done_id_ = pending_id_;
  last_ = out;
}

void ControlCycle::Measure(const CycleTiming& timing, std::int64_t work_start_ns, std::int64_t work_end_ns,
                           std::uint64_t rx_before) {
  ControllerProfile& p = *profile_;
  p.cycle_compute.Record(work_end_ns - work_start_ns);
  // On a virtual clock the wake-up is exact and the bus has no arrival times: the work stands in.
  if (lockstep_ == nullptr) {
    p.cycle_wakeup.Record((timing.woke - timing.scheduled).count());
    if (transport_ != nullptr && transport_->frames_received() != rx_before) {
      p.can_rx_to_tx.Record(work_end_ns - transport_->newest_received_ns());
    }
  } else {
    p.can_rx_to_tx.Record(work_end_ns - work_start_ns);
  }
  // The first set point of a motion planned on a frame went out in this Write.
  if (motion_observed_ns_ >= 0 && !motion_.idle()) {
    p.end_to_end.Record(timing.woke.time_since_epoch().count() + (work_end_ns - work_start_ns) - motion_observed_ns_);
    motion_observed_ns_ = -1;
  }
  if (p.cycle_ring) p.cycle_ring->Complete("cycle", work_start_ns, work_end_ns - work_start_ns, timing.index);
}

void ControlCycle::Publish(const CycleTiming& timing) {
  RobotState& s = state_.Back();
  s.cycle = timing.index;
  s.time_ns = timing.scheduled.time_since_epoch().count();
  s.q_actual_rad = hardware_.arm_positions_rad();
  s.q_command_rad = hardware_.arm_commanded_rad();
  s.p_BT_m = kinematics_.Forward(s.q_actual_rad).translation();
  s.gripper = hardware_.gripper_status();
  s.arm = hardware_.arm_state();
  s.gripper_state = hardware_.gripper_state();
  s.motion = last_.status;
  s.motion_error = motion_.error();
  s.command_done = done_id_;
  s.arm_stopped = hardware_.arm_stopped();
  s.estop_latched = estop_latched_;
  s.setpoint_refused = setpoint_refused_;
  s.refused_joint = refused_joint_;
  s.fault = hardware_.first_fault();
  s.commands_dropped = dropped_;
  hold_ = lockstep_ != nullptr && MissionEvent(published_, s);
  published_ = s;
  state_.Publish();
}

}  // namespace foresight::rt
