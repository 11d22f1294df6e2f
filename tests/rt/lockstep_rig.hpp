// Test rig: the controller's cycle in lockstep with the drive emulators on a virtual bus (virtual
// time); the test steps it, or runs it on a cycle thread.
#pragma once

#include "alloc_counter.hpp"
#include "foresight/drivers/device_config.hpp"
#include "foresight/drivers/virtual_can_bus.hpp"
#include "foresight/rt/control_cycle.hpp"
#include "foresight/sim_hil/drive_emulator.hpp"
#include "test_files.hpp"

#include <gtest/gtest.h>

namespace foresight::rt::testing {

using drivers::Primitive;
using foresight::testing::ThreadAllocationCount;

// The drives on the other side of a virtual bus, advanced in 4 sub-steps per control period.
class EmulatedDrives final : public LockstepPlant {
 public:
  EmulatedDrives(drivers::VirtualCanBus& bus, drivers::VirtualCanPort& port, const drivers::DeviceConfig& config,
                 const sim_hil::DriveEmulatorOptions& options)
      : bus_(bus), drives(config, port, options), config_(&config) {}
  void AdvanceTo(std::int64_t now_ns) override {
    // The plant's own allocations are not the cycle's: counted apart.
    const std::uint64_t before = ThreadAllocationCount();
    for (int k = 1; k <= 4; ++k) {
      const std::int64_t t = last_ns_ + (now_ns - last_ns_) * k / 4;
      bus_.AdvanceTo(t);
      drives.Step(t);
    }
    last_ns_ = now_ns;
    if (kinematics != nullptr) {
      const Eigen::Vector3d p = kinematics->Forward(JointPositions()).translation();
      tool_path.push_back(p);
      gripper_path.push_back(drives.drive(config_->GripperNode()).position());
      // A drive fault once the tool is low and moving along +x past `fault_after_x_m` (mid-push).
      if (fault_node >= 0 && !fault_injected && p.z() < 0.02 && p.x() > fault_after_x_m) {
        if (fault_code != 0) drives.drive(fault_node).InjectFault(fault_code);
        if (fault_code == 0) drives.drive(fault_node).SetHeartbeatMuted(true);  // a drive gone quiet
        fault_injected = true;
        fault_at_path = tool_path.size();
      }
      // The quiet drive speaks again 400 ms later (a loose connector), so it can be recovered.
      if (fault_injected && fault_code == 0 && tool_path.size() == fault_at_path + 100) {
        drives.drive(fault_node).SetHeartbeatMuted(false);
      }
    }
    own_allocations += ThreadAllocationCount() - before;
  }
  // The emulated axes' positions, by joint.
  drivers::JointVector JointPositions() {
    drivers::JointVector q;
    for (int j = 0; j < drivers::kArmJoints; ++j) q[j] = drives.drive(config_->AxisNode(j)).position();
    return q;
  }
  drivers::VirtualCanBus& bus_;
  sim_hil::DriveEmulatorSet drives;
  const drivers::DeviceConfig* config_;
  // Set to record the tool point of the emulated joints after every period.
  const drivers::Ur5eKinematics* kinematics = nullptr;
  std::vector<Eigen::Vector3d> tool_path;
  // Set to fault this drive mid-push (needs kinematics): EMCY `fault_code`, or with code 0 its
  // heartbeat falls silent for 400 ms.
  int fault_node = -1;
  std::uint16_t fault_code = 0;
  double fault_after_x_m = 0.43;
  bool fault_injected = false;
  std::size_t fault_at_path = 0;
  std::vector<double> gripper_path;  // the gripper's opening (mm) after every period, with tool_path
  std::int64_t last_ns_ = 0;
  std::uint64_t own_allocations = 0;
};

// A home pose with the tool 0.3 m above the table at (0.45, 0), pointing down, the elbow up
// (the base turned to face +x: nearer q1 = 0 the solution folds the elbow down onto the table).
inline drivers::JointVector Home(const drivers::Ur5eKinematics& k) {
  drivers::JointVector q_ref;
  q_ref << 3.14159, -1.6, 1.6, -1.57, -1.57, 0.0;
  drivers::JointVector q;
  EXPECT_TRUE(k.Inverse(drivers::Ur5eKinematics::TopDownPose({0.45, 0.0, 0.3}, 0.0), q_ref, q));
  return q;
}

// The controller's cycle in lockstep with emulated drives, stepped by the test (virtual time).
struct Rig {
  explicit Rig(const ControlConfig& control = {})
      : config(drivers::LoadDeviceConfig(foresight::testing::SourceConfigFile("drives.yaml"))),
        kinematics(config.arm.tool_length_m),
        bus(drivers::VirtualBusOptions{.seed = 1}),
        master_port(bus.AddPort()),
        drive_port(bus.AddPort()),
        hardware(config, master_port),
        motion(kinematics, drivers::MotionLimitsFromConfig(config), 1.0 / config.bus.cycle_rate_hz),
        commands(16),
        plant(bus, drive_port, config, Options(kinematics)),
        cycle(hardware, motion, kinematics, commands, state, control, &plant) {}

  static sim_hil::DriveEmulatorOptions Options(const drivers::Ur5eKinematics& k) {
    sim_hil::DriveEmulatorOptions o;
    const drivers::JointVector q = Home(k);
    for (int j = 0; j < 6; ++j) o.initial_joint_rad[static_cast<std::size_t>(j)] = q[j];
    return o;
  }
  void Step() {
    cycle.Cycle({index, TimePoint(Nanoseconds(now_ns)), TimePoint(Nanoseconds(now_ns))});
    ++index;
    now_ns += config.bus.CyclePeriodNs();
    state.Update();
  }
  template <class Until>
  bool RunUntil(Until done, int max_cycles) {
    for (int n = 0; n < max_cycles; ++n) {
      Step();
      if (done(state.Front())) return true;
    }
    return false;
  }
  void Send(ControlCommand::Kind kind) {
    ControlCommand c;
    c.kind = kind;
    ASSERT_TRUE(commands.TryPush(c));
  }
  void SendMotion(std::uint64_t id, std::initializer_list<Primitive> primitives) {
    ControlCommand c;
    c.kind = ControlCommand::Kind::kMotion;
    c.id = id;
    for (const Primitive& p : primitives) c.primitives[static_cast<std::size_t>(c.count++)] = p;
    ASSERT_TRUE(commands.TryPush(c));
  }
  void BringUp() {
    Send(ControlCommand::Kind::kConfigure);
    ASSERT_TRUE(RunUntil([&](const RobotState&) { return AllInactive(); }, 500));
    Send(ControlCommand::Kind::kActivate);
    ASSERT_TRUE(RunUntil(
        [](const RobotState& s) {
          return s.arm == drivers::LifecycleState::kActive && s.gripper_state == drivers::LifecycleState::kActive;
        },
        500));
  }
  bool AllInactive() const {
    for (int i = 0; i < static_cast<int>(config.nodes.size()); ++i) {
      if (hardware.node_state(i) != drivers::LifecycleState::kInactive) return false;
    }
    return true;
  }

  drivers::DeviceConfig config;
  drivers::Ur5eKinematics kinematics;
  drivers::VirtualCanBus bus;
  drivers::VirtualCanPort& master_port;
  drivers::VirtualCanPort& drive_port;
  drivers::RobotHardware hardware;
  drivers::MotionGenerator motion;
  SpscQueue<ControlCommand> commands;
  TripleBuffer<RobotState> state;
  EmulatedDrives plant;
  ControlCycle cycle;
  std::int64_t now_ns = 0, index = 0;
};

}  // namespace foresight::rt::testing
