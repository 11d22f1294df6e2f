#include "foresight/drivers/robot_hardware.hpp"

#include <cmath>
#include <cstdio>

namespace foresight::drivers {
namespace {

// Dictionary entries the configure scripts touch (CiA 301 / CiA 402).
constexpr std::uint16_t kDeviceType = 0x1000;
constexpr std::uint16_t kProducerHeartbeatTime = 0x1017;
constexpr std::uint16_t kConsumerHeartbeatTime = 0x1016;
constexpr std::uint16_t kModesOfOperation = 0x6060;
constexpr std::uint16_t kFollowingErrorWindow = 0x6065;
constexpr std::uint16_t kProfileVelocity = 0x6081;
constexpr std::uint32_t kCia402Profile = 402;  // device type, low 16 bits

constexpr double kJumpFactor = 1.5;
// A position sample further from the last plausible one than this many times the axis's maximum
// velocity over the time between them is out of reach; this many in a row are an encoder fault.
constexpr double kEncoderReachFactor = 2.0;
constexpr double kEncoderSlackRad = 1e-3;
constexpr int kEncoderRun = 3;

bool IsRunning(LifecycleState s) {
  return s == LifecycleState::kInactive || s == LifecycleState::kActivating || s == LifecycleState::kActive ||
         s == LifecycleState::kDeactivating;
}

}  // namespace

const char* LifecycleStateName(LifecycleState state) {
  switch (state) {
    case LifecycleState::kUnconfigured:
      return "unconfigured";
    case LifecycleState::kConfiguring:
      return "configuring";
    case LifecycleState::kInactive:
      return "inactive";
    case LifecycleState::kActivating:
      return "activating";
    case LifecycleState::kActive:
      return "active";
    case LifecycleState::kDeactivating:
      return "deactivating";
    case LifecycleState::kError:
      return "error";
  }
  return "unknown";
}

const char* FaultReasonName(FaultReason reason) {
  switch (reason) {
    case FaultReason::kNone:
      return "no fault";
    case FaultReason::kHeartbeatLost:
      return "heartbeat lost";
    case FaultReason::kEmergency:
      return "emergency";
    case FaultReason::kDriveFault:
      return "drive fault";
    case FaultReason::kSdoFailed:
      return "SDO failed";
    case FaultReason::kPdoTimeout:
      return "TPDO timeout";
    case FaultReason::kUnexpectedBoot:
      return "unexpected boot-up";
    case FaultReason::kNotOperational:
      return "not operational";
    case FaultReason::kBusOff:
      return "bus-off";
    case FaultReason::kSetPointJump:
      return "set point jump";
    case FaultReason::kDependency:
      return "stopped by a dependency";
    case FaultReason::kEncoderFault:
      return "encoder fault";
  }
  return "unknown";
}

RobotHardware::RobotHardware(const DeviceConfig& config, CanTransport& transport)
    : config_(config),
      master_(config, transport),
      devices_(config.nodes.size()),
      gripper_node_(config.GripperNode()),
      gripper_(gripper_node_ >= 0 ? config.nodes[static_cast<std::size_t>(gripper_node_)].gripper : GripperConfig{}),
      cycle_period_s_(1.0 / config.bus.cycle_rate_hz) {
  for (int j = 0; j < kArmJoints; ++j) axis_node_[static_cast<std::size_t>(j)] = config.AxisNode(j);
  // Configure scripts: check the profile, then heartbeat producer, mode and mode parameters.
  for (std::size_t i = 0; i < config.nodes.size(); ++i) {
    const NodeConfig& n = config.nodes[i];
    const int node = static_cast<int>(i);
    master_.AddSdoStep(node, SdoStep{kDeviceType, 0, kCia402Profile, 4, true, 0xFFFF});
    master_.AddSdoStep(
        node, SdoStep{kProducerHeartbeatTime, 0, static_cast<std::uint32_t>(n.heartbeat_period_ms), 2, false, 0});
    // The drive watches the controller's heartbeat: (node id << 16) | consumer time in ms.
    const std::uint32_t consumer = (static_cast<std::uint32_t>(config.bus.master_node_id) << 16) |
                                   static_cast<std::uint32_t>(config.bus.master_heartbeat_timeout_ms);
    if (config.bus.master_heartbeat_timeout_ms > 0)
      master_.AddSdoStep(node, SdoStep{kConsumerHeartbeatTime, 1, consumer, 4, false, 0});
    if (n.role == NodeRole::kArmAxis) {
      master_.AddSdoStep(
          node, SdoStep{kModesOfOperation, 0, static_cast<std::uint8_t>(kModeCyclicSynchronousPosition), 1, false, 0});
      const auto window =
          static_cast<std::uint32_t>(std::lround(n.axis.following_error_limit_rad * n.axis.counts_per_rad));
      master_.AddSdoStep(node, SdoStep{kFollowingErrorWindow, 0, window, 4, false, 0});
    } else {
      master_.AddSdoStep(node,
                         SdoStep{kModesOfOperation, 0, static_cast<std::uint8_t>(kModeProfilePosition), 1, false, 0});
      const auto velocity =
          static_cast<std::uint32_t>(std::lround(n.gripper.profile_velocity_mm_s * n.gripper.counts_per_mm));
      master_.AddSdoStep(node, SdoStep{kProfileVelocity, 0, velocity, 4, false, 0});
    }
  }
}

void RobotHardware::StartConfigure(int node, std::int64_t now_ns) {
  Device& d = devices_[static_cast<std::size_t>(node)];
  d.state = LifecycleState::kConfiguring;
  d.step = Step::kWaitBoot;
  d.configure_since_ns = now_ns;
  d.fault = FaultRecord{};
  d.drive.SetGoal(Cia402Drive::Goal::kDisabled);
  d.drive.RequestFaultReset();
  d.encoder_known = false;
  d.implausible_run = 0;
  master_.ClearFaults(node);
  master_.EnablePdos(node, false);
  // A node that never speaks is a fault: the heartbeat consumer runs from here on.
  master_.ArmHeartbeat(node, now_ns);
  master_.SendNmt(NmtCommand::kEnterPreOperational, node);
}

void RobotHardware::Configure(std::int64_t now_ns) {
  for (int i = 0; i < static_cast<int>(devices_.size()); ++i) {
    if (devices_[static_cast<std::size_t>(i)].state == LifecycleState::kUnconfigured) StartConfigure(i, now_ns);
  }
}

void RobotHardware::Activate() {
  for (Device& d : devices_) {
    if (d.state == LifecycleState::kInactive) {
      d.state = LifecycleState::kActivating;
      d.drive.SetGoal(Cia402Drive::Goal::kEnabled);
    }
  }
}

void RobotHardware::QuickStop(bool on) {
  for (Device& d : devices_) {
    if (d.state == LifecycleState::kActive || d.state == LifecycleState::kActivating) {
      d.drive.SetGoal(on ? Cia402Drive::Goal::kQuickStop : Cia402Drive::Goal::kEnabled);
    }
  }
}

void RobotHardware::Deactivate() {
  for (Device& d : devices_) {
    if (d.state == LifecycleState::kActive || d.state == LifecycleState::kActivating) {
      d.state = LifecycleState::kDeactivating;
      d.drive.SetGoal(Cia402Drive::Goal::kDisabled);
    }
  }
}

void RobotHardware::Recover(std::int64_t now_ns) {
  if (master_.bus_off()) return;
  for (int i = 0; i < static_cast<int>(devices_.size()); ++i) {
    if (devices_[static_cast<std::size_t>(i)].state == LifecycleState::kError) StartConfigure(i, now_ns);
  }
  recover_requested_ = arm_stopped_;
}

void RobotHardware::Fail(int node, FaultReason reason, std::uint32_t code, std::int64_t now_ns) {
  Device& d = devices_[static_cast<std::size_t>(node)];
  if (d.state == LifecycleState::kError) return;
  d.state = LifecycleState::kError;
  d.fault = FaultRecord{reason, node, code, now_ns};
  // The faulted drive is taken out of operation; its target follows its actual position.
  d.drive.SetGoal(Cia402Drive::Goal::kDisabled);
  if (first_fault_.reason == FaultReason::kNone) first_fault_ = d.fault;
  StopArm(node, now_ns);
}

void RobotHardware::StopArm(int cause_node, std::int64_t now_ns) {
  if (arm_stopped_) return;
  arm_stopped_ = true;
  // Healthy devices hold: axes keep their last set point, the gripper its opening.
  gripper_.Hold();
  for (int i = 0; i < static_cast<int>(devices_.size()); ++i) {
    Device& d = devices_[static_cast<std::size_t>(i)];
    if (i != cause_node && d.state != LifecycleState::kError && d.fault.reason == FaultReason::kNone) {
      d.fault = FaultRecord{FaultReason::kDependency, i,
                            cause_node < 0 ? kArmCause : static_cast<std::uint32_t>(cause_node), now_ns};
    }
  }
}

void RobotHardware::CheckEncoder(int node, std::int64_t now_ns) {
  Device& d = devices_[static_cast<std::size_t>(node)];
  const NodeStatus& s = master_.status(node);
  if (s.tpdo_count == d.encoder_tpdo) return;
  d.encoder_tpdo = s.tpdo_count;
  const NodeConfig& n = config_.nodes[static_cast<std::size_t>(node)];
  const double sample = master_.data(node).position_actual / n.axis.counts_per_rad;
  // The reach counts from the last plausible sample's cycle: lost TPDOs widen it.
  const double since_s = static_cast<double>(now_ns - d.encoder_since_ns) * 1e-9 + cycle_period_s_;
  const double reach = kEncoderReachFactor * n.axis.max_velocity_rad_s * since_s + kEncoderSlackRad;
  if (!d.encoder_known || std::abs(sample - d.actual_rad) <= reach) {
    d.encoder_known = true;
    d.actual_rad = sample;
    d.encoder_since_ns = now_ns;
    d.implausible_run = 0;
    return;
  }
  // Out of reach: set aside (the last plausible sample stands); a run of them is the encoder.
  ++samples_set_aside_;
  if (++d.implausible_run >= kEncoderRun)
    Fail(node, FaultReason::kEncoderFault, static_cast<std::uint32_t>(d.implausible_run), now_ns);
}

void RobotHardware::CheckNode(int node, std::int64_t now_ns) {
  Device& d = devices_[static_cast<std::size_t>(node)];
  const NodeStatus& s = master_.status(node);
  // Faults the master saw, in order of how much they explain.
  if ((s.faults & node_fault::kSdoFailed) != 0) return Fail(node, FaultReason::kSdoFailed, s.sdo_abort_code, now_ns);
  if ((s.faults & node_fault::kHeartbeatLost) != 0) return Fail(node, FaultReason::kHeartbeatLost, 0, now_ns);
  if ((s.faults & node_fault::kUnexpectedBoot) != 0) return Fail(node, FaultReason::kUnexpectedBoot, 0, now_ns);
  if ((s.faults & node_fault::kEmergency) != 0)
    return Fail(node, FaultReason::kEmergency, s.last_emcy.error_code, now_ns);
  if ((s.faults & node_fault::kPdoTimeout) != 0) return Fail(node, FaultReason::kPdoTimeout, 0, now_ns);
  if (!IsRunning(d.state)) return;
  if (d.drive.faulted()) {
    return Fail(node, FaultReason::kDriveFault, s.last_emcy.error_code, now_ns);
  }
  if (s.nmt_state != NmtState::kOperational) {
    return Fail(node, FaultReason::kNotOperational, static_cast<std::uint32_t>(s.nmt_state), now_ns);
  }
}

HardwareStatus RobotHardware::Read(std::int64_t now_ns) {
  now_ns_ = now_ns;
  master_.ProcessInputs(now_ns);
  // Bus-off stops everything at once.
  if (master_.bus_off()) {
    if (first_fault_.reason == FaultReason::kNone) first_fault_ = FaultRecord{FaultReason::kBusOff, -1, 0, now_ns};
    for (int i = 0; i < static_cast<int>(devices_.size()); ++i) {
      if (devices_[static_cast<std::size_t>(i)].state != LifecycleState::kUnconfigured)
        Fail(i, FaultReason::kBusOff, 0, now_ns);
    }
  }
  for (int i = 0; i < static_cast<int>(devices_.size()); ++i) {
    Device& d = devices_[static_cast<std::size_t>(i)];
    if (d.state == LifecycleState::kUnconfigured || d.state == LifecycleState::kError) continue;
    d.drive.Observe(master_.data(i).statusword);
    CheckNode(i, now_ns);
    if (config_.nodes[static_cast<std::size_t>(i)].role == NodeRole::kArmAxis && d.state != LifecycleState::kError)
      CheckEncoder(i, now_ns);
    const NodeStatus& s = master_.status(i);
    switch (d.state) {
      case LifecycleState::kConfiguring:
        // Alive (a heartbeat since configure began): run the script. Then start the node and
        // exchange PDOs; inactive once a TPDO says where the drive is.
        if (d.step == Step::kWaitBoot && s.heartbeat_seen && s.last_heartbeat_ns >= d.configure_since_ns) {
          master_.StartScript(i, now_ns);
          d.step = Step::kScript;
        } else if (d.step == Step::kScript && s.script == ScriptState::kDone) {
          master_.SendNmt(NmtCommand::kStart, i);
          master_.EnablePdos(i, true);
          d.tpdo_count_at_start = s.tpdo_count;
          d.step = Step::kStarting;
        } else if (d.step == Step::kStarting && s.tpdo_count > d.tpdo_count_at_start &&
                   s.nmt_state == NmtState::kOperational && !d.drive.faulted()) {
          d.commanded = ActualRad(i);
          d.state = LifecycleState::kInactive;
        }
        break;
      case LifecycleState::kActivating:
        // The target sent while enabling was the actual position: the set point holds it.
        if (d.drive.enabled()) d.state = LifecycleState::kActive;
        break;
      case LifecycleState::kDeactivating:
        if (!d.drive.enabled()) d.state = LifecycleState::kInactive;
        break;
      default:
        break;
    }
  }
  // After Recover(), the arm runs again once every device is active.
  if (arm_stopped_ && recover_requested_) {
    bool all_active = true;
    for (const Device& d : devices_) all_active = all_active && d.state == LifecycleState::kActive;
    if (all_active) {
      arm_stopped_ = false;
      recover_requested_ = false;
      for (Device& d : devices_) d.fault = FaultRecord{};
      first_fault_ = FaultRecord{};
    }
  }
  for (const Device& d : devices_) {
    if (d.state == LifecycleState::kError) return HardwareStatus::kError;
  }
  return arm_stopped_ ? HardwareStatus::kError : HardwareStatus::kOk;
}

HardwareStatus RobotHardware::Write() {
  for (int i = 0; i < static_cast<int>(devices_.size()); ++i) {
    Device& d = devices_[static_cast<std::size_t>(i)];
    if (!master_.pdos_enabled(i)) continue;
    DriveProcessData& pd = master_.data(i);
    const NodeConfig& n = config_.nodes[static_cast<std::size_t>(i)];
    std::uint16_t cw = d.drive.Update(pd.statusword);
    if (n.role == NodeRole::kArmAxis) {
      pd.modes_of_operation = kModeCyclicSynchronousPosition;
      // Not enabled: the target follows the actual position, so enabling cannot jump. While the
      // arm is stopped it keeps the held set point instead (a drive that dropped out mid-motion
      // lags it), and the copy happens once Recover has released the arm, before any enable.
      if (d.drive.hold_target() && !arm_stopped_) d.commanded = ActualRad(i);
      pd.target_position = static_cast<std::int32_t>(std::lround(d.commanded * n.axis.counts_per_rad));
    } else {
      pd.modes_of_operation = kModeProfilePosition;
      const bool live = d.drive.enabled() && d.state != LifecycleState::kError;
      cw = static_cast<std::uint16_t>(cw | gripper_.Update(pd, live, pd));
    }
    pd.controlword = cw;
  }
  // The heartbeat before the outputs: SendOutputs flushes, so it goes out in this cycle on
  // every transport (CAN over UDP sends what Flush sends).
  master_.ProduceHeartbeat(now_ns_);
  master_.SendOutputs();
  return master_.bus_off() ? HardwareStatus::kError : HardwareStatus::kOk;
}

bool RobotHardware::SetArmTargets(const JointVector& q_rad) {
  if (arm_state() != LifecycleState::kActive) return false;
  // A set point further than the axis can go in one cycle is a bug upstream: stop, hold.
  for (int j = 0; j < kArmJoints; ++j) {
    const auto node = static_cast<std::size_t>(axis_node_[static_cast<std::size_t>(j)]);
    const double limit = kJumpFactor * config_.nodes[node].axis.max_velocity_rad_s * cycle_period_s_;
    if (!std::isfinite(q_rad[j]) || std::abs(q_rad[j] - devices_[node].commanded) > limit) {
      if (first_fault_.reason == FaultReason::kNone) {
        first_fault_ = FaultRecord{FaultReason::kSetPointJump, -1, static_cast<std::uint32_t>(j), now_ns_};
      }
      StopArm(-1, now_ns_);
      return false;
    }
  }
  for (int j = 0; j < kArmJoints; ++j) {
    devices_[static_cast<std::size_t>(axis_node_[static_cast<std::size_t>(j)])].commanded = q_rad[j];
  }
  return true;
}

bool RobotHardware::CommandGripper(double opening_mm, double force_limit_n) {
  if (gripper_state() != LifecycleState::kActive || arm_stopped_) return false;
  gripper_.Command(opening_mm, force_limit_n);
  return true;
}

LifecycleState RobotHardware::arm_state() const {
  if (arm_stopped_) return LifecycleState::kError;
  // The least advanced axis decides.
  LifecycleState least = LifecycleState::kActive;
  for (int node : axis_node_) {
    const LifecycleState s = devices_[static_cast<std::size_t>(node)].state;
    if (s == LifecycleState::kError) return s;
    if (static_cast<int>(s) < static_cast<int>(least)) least = s;
  }
  if (gripper_node_ >= 0 && devices_[static_cast<std::size_t>(gripper_node_)].state == LifecycleState::kError) {
    return LifecycleState::kError;
  }
  return least;
}

LifecycleState RobotHardware::gripper_state() const {
  return gripper_node_ < 0 ? LifecycleState::kUnconfigured : devices_[static_cast<std::size_t>(gripper_node_)].state;
}

double RobotHardware::ActualRad(int node) const {
  const Device& d = devices_[static_cast<std::size_t>(node)];
  if (d.encoder_known) return d.actual_rad;
  return master_.data(node).position_actual / config_.nodes[static_cast<std::size_t>(node)].axis.counts_per_rad;
}

JointVector RobotHardware::arm_positions_rad() const {
  JointVector q;
  for (int j = 0; j < kArmJoints; ++j) q[j] = ActualRad(axis_node_[static_cast<std::size_t>(j)]);
  return q;
}

JointVector RobotHardware::arm_commanded_rad() const {
  JointVector q;
  for (int j = 0; j < kArmJoints; ++j)
    q[j] = devices_[static_cast<std::size_t>(axis_node_[static_cast<std::size_t>(j)])].commanded;
  return q;
}

std::string RobotHardware::DescribeFault(const FaultRecord& fault) const {
  char buffer[256];
  std::string where = "bus";
  if (fault.node >= 0) {
    const NodeConfig& n = config_.nodes[static_cast<std::size_t>(fault.node)];
    where = "node " + std::to_string(n.node_id) + " '" + n.name + "'";
  } else if (fault.reason == FaultReason::kSetPointJump) {
    where = "arm";
  }
  switch (fault.reason) {
    case FaultReason::kNone:
      return "no fault";
    case FaultReason::kHeartbeatLost:
      std::snprintf(buffer, sizeof buffer, "heartbeat lost (silent for more than %d ms)",
                    config_.nodes[static_cast<std::size_t>(fault.node)].heartbeat_timeout_ms);
      break;
    case FaultReason::kEmergency:
      std::snprintf(buffer, sizeof buffer, "emergency 0x%04X (%s)", fault.code,
                    EmergencyCodeName(static_cast<std::uint16_t>(fault.code)));
      break;
    case FaultReason::kDriveFault:
      std::snprintf(buffer, sizeof buffer, "drive fault, last emergency 0x%04X (%s)", fault.code,
                    EmergencyCodeName(static_cast<std::uint16_t>(fault.code)));
      break;
    case FaultReason::kSdoFailed: {
      const NodeStatus& s = master_.status(fault.node);
      std::snprintf(buffer, sizeof buffer, "SDO step %d failed: %s 0x%08X (%s)", s.script_step,
                    s.sdo_status == SdoStatus::kDone ? "unexpected value" : SdoStatusName(s.sdo_status),
                    s.sdo_status == SdoStatus::kDone ? s.sdo_value_read : fault.code,
                    s.sdo_status == SdoStatus::kDone ? "read back" : SdoAbortText(fault.code));
      break;
    }
    case FaultReason::kPdoTimeout:
      std::snprintf(buffer, sizeof buffer, "no TPDO for %d cycles", CanopenMaster::kPdoTimeoutCycles);
      break;
    case FaultReason::kNotOperational:
      std::snprintf(buffer, sizeof buffer, "heartbeat reports %s", NmtStateName(static_cast<NmtState>(fault.code)));
      break;
    case FaultReason::kSetPointJump:
      std::snprintf(buffer, sizeof buffer, "set point jump on joint %u (rejected, arm holding)", fault.code);
      break;
    case FaultReason::kEncoderFault:
      std::snprintf(buffer, sizeof buffer, "encoder fault: %u position samples in a row out of the axis's reach",
                    fault.code);
      break;
    case FaultReason::kDependency: {
      if (fault.code == kArmCause) {
        std::snprintf(buffer, sizeof buffer, "holding: the arm stopped");
      } else {
        const NodeConfig& cause = config_.nodes[fault.code];
        std::snprintf(buffer, sizeof buffer, "holding: node %d '%s' failed", cause.node_id, cause.name.c_str());
      }
      break;
    }
    default:
      std::snprintf(buffer, sizeof buffer, "%s", FaultReasonName(fault.reason));
      break;
  }
  return where + ": " + buffer;
}

}  // namespace foresight::drivers
