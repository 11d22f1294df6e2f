// The arm and gripper as one hardware interface (ros2_control style) over a CANopen master:
// a lifecycle per device (unconfigured -> configuring -> inactive -> activating -> active, and
// error), Read()/Write() once per cycle returning a status, commands accepted only while active.
//
// Dependencies: the arm needs its six axes and the gripper; a faulted device stops the arm in a
// safe state (every healthy axis holds its last commanded position, the gripper holds its
// opening: no jump, no drop) until Recover() and Activate() bring the devices back.
//
// Phases: the constructor is configure time (allocates); Configure/Activate/Deactivate/Recover
// only set requests; Read, Write and the commands are RT-safe (no allocation, lock, log or
// throw). DescribeFault is not RT-safe. One thread; the transport and the configuration must
// outlive this object.
#pragma once

#include "foresight/drivers/canopen_master.hpp"
#include "foresight/drivers/cia402.hpp"
#include "foresight/drivers/gripper_drive.hpp"
#include "foresight/drivers/ur5e_kinematics.hpp"

#include <cstdint>
#include <string>
#include <vector>

namespace foresight::drivers {

enum class LifecycleState : std::uint8_t {
  kUnconfigured,
  kConfiguring,
  kInactive,
  kActivating,
  kActive,
  kDeactivating,
  kError
};
const char* LifecycleStateName(LifecycleState state);

enum class FaultReason : std::uint8_t {
  kNone,
  kHeartbeatLost,
  kEmergency,   // code: EMCY error code
  kDriveFault,  // statusword says Fault; code: last EMCY error code
  kSdoFailed,   // code: abort code (0 when a read value did not match)
  kPdoTimeout,
  kUnexpectedBoot,
  kNotOperational,  // heartbeat reports a state other than operational
  kBusOff,
  kSetPointJump,  // code: joint index
  kDependency,    // holding because another device failed (code: its node index, kArmCause for the arm)
  kEncoderFault,  // position samples out of the axis's reach, several in a row (code: how many); no automatic recovery
};
const char* FaultReasonName(FaultReason reason);

struct FaultRecord {
  FaultReason reason = FaultReason::kNone;
  int node = -1;  // node index in the configuration; -1 for the bus or the arm as a whole
  std::uint32_t code = 0;
  std::int64_t time_ns = 0;
};

inline constexpr std::uint32_t kArmCause = 0xFFFFFFFF;

enum class HardwareStatus : std::uint8_t { kOk, kError };

class RobotHardware {
 public:
  RobotHardware(const DeviceConfig& config, CanTransport& transport);
  RobotHardware(const RobotHardware&) = delete;
  RobotHardware& operator=(const RobotHardware&) = delete;

  // Lifecycle requests; each completes over the following cycles.
  void Configure(std::int64_t now_ns);  // unconfigured nodes: wait for a heartbeat, SDO script, NMT start
  void Activate();                      // inactive nodes: CiA 402 enable (target = actual first)
  void Deactivate();                    // active nodes: disable operation
  void Recover(std::int64_t now_ns);    // nodes in error: fault reset, then configure again
  // E-stop: every active device's drive to CiA 402 Quick Stop Active (stopped, held), until
  // QuickStop(false) walks them back to Operation Enabled. RT-safe.
  void QuickStop(bool on);

  // Per cycle: Read() drains the bus and advances lifecycles; Write() sends commands and SYNC.
  HardwareStatus Read(std::int64_t now_ns);
  HardwareStatus Write();

  // Arm set points (rad) for the next SYNC. Rejected (false, nothing changes) unless the arm is
  // active; a step larger than 1.5 x max velocity x cycle period on any joint is rejected and
  // stops the arm (kSetPointJump).
  bool SetArmTargets(const JointVector& q_rad);
  // Gripper target opening (mm) and force limit (N); rejected unless the gripper is active.
  bool CommandGripper(double opening_mm, double force_limit_n);

  LifecycleState node_state(int node) const { return devices_[static_cast<std::size_t>(node)].state; }
  int num_nodes() const { return static_cast<int>(devices_.size()); }
  LifecycleState arm_state() const;
  LifecycleState gripper_state() const;
  bool arm_stopped() const { return arm_stopped_; }
  JointVector arm_positions_rad() const;  // actual, from the latest TPDOs
  JointVector arm_commanded_rad() const;  // the set points being sent
  const GripperStatus& gripper_status() const { return gripper_.status(); }
  const FaultRecord& first_fault() const { return first_fault_; }
  const FaultRecord& node_fault(int node) const { return devices_[static_cast<std::size_t>(node)].fault; }
  const CanopenMaster& master() const { return master_; }
  // Position samples set aside as out of their axis's reach (a corrupted frame, a jumping encoder).
  std::uint64_t encoder_samples_set_aside() const { return samples_set_aside_; }
  // Configure time: frames with this id latch an e-stop request (CanopenMaster::WatchEStopId).
  void WatchEStopId(std::uint32_t id) { master_.WatchEStopId(id); }
  // Per cycle: whether an e-stop frame arrived in the last Read.
  bool TakeEStopFrame() { return master_.TakeEStop(); }
  const Cia402Drive& drive(int node) const { return devices_[static_cast<std::size_t>(node)].drive; }
  double cycle_period_s() const { return cycle_period_s_; }

  // "node 3 'elbow': heartbeat lost (silent for more than 250 ms)" and the like. Not RT-safe.
  std::string DescribeFault(const FaultRecord& fault) const;

 private:
  enum class Step : std::uint8_t { kWaitBoot, kScript, kStarting };
  struct Device {
    LifecycleState state = LifecycleState::kUnconfigured;
    Step step = Step::kWaitBoot;
    std::int64_t configure_since_ns = 0;
    Cia402Drive drive;
    FaultRecord fault;
    std::uint64_t tpdo_count_at_start = 0;
    double commanded = 0.0;  // rad for axes (the gripper keeps its own)
    // The last plausible position sample (axes): a sample the axis could not have reached since
    // is set aside; kEncoderRun of them in a row fault the axis.
    bool encoder_known = false;
    double actual_rad = 0.0;
    std::uint64_t encoder_tpdo = 0;
    std::int64_t encoder_since_ns = 0;  // when the last plausible sample came
    int implausible_run = 0;
  };

  void StartConfigure(int node, std::int64_t now_ns);
  void Fail(int node, FaultReason reason, std::uint32_t code, std::int64_t now_ns);
  void CheckNode(int node, std::int64_t now_ns);
  void StopArm(int cause_node, std::int64_t now_ns);
  double ActualRad(int node) const;
  void CheckEncoder(int node, std::int64_t now_ns);

  const DeviceConfig& config_;
  CanopenMaster master_;
  std::vector<Device> devices_;
  std::array<int, kArmJoints> axis_node_{};
  int gripper_node_ = -1;
  GripperDrive gripper_;
  FaultRecord first_fault_;
  bool arm_stopped_ = false;
  bool recover_requested_ = false;
  double cycle_period_s_;
  std::uint64_t samples_set_aside_ = 0;
  std::int64_t now_ns_ = 0;
};

}  // namespace foresight::drivers
