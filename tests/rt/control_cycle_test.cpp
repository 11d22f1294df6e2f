#include "foresight/rt/control_cycle.hpp"

#include "alloc_counter.hpp"
#include "foresight/drivers/device_config.hpp"
#include "foresight/drivers/virtual_can_bus.hpp"
#include "foresight/sim_hil/drive_emulator.hpp"

#include <gtest/gtest.h>

#include <thread>

namespace foresight::rt {
namespace {

using drivers::Primitive;

// The drives on the other side of a virtual bus, advanced in 4 sub-steps per control period.
class EmulatedDrives final : public LockstepPlant {
 public:
  EmulatedDrives(drivers::VirtualCanBus& bus, drivers::VirtualCanPort& port, const drivers::DeviceConfig& config,
                 const sim_hil::DriveEmulatorOptions& options)
      : bus_(bus), drives(config, port, options) {}
  void AdvanceTo(std::int64_t now_ns) override {
    // The plant's own allocations are not the cycle's: counted apart.
    const std::uint64_t before = testing::ThreadAllocationCount();
    for (int k = 1; k <= 4; ++k) {
      const std::int64_t t = last_ns_ + (now_ns - last_ns_) * k / 4;
      bus_.AdvanceTo(t);
      drives.Step(t);
    }
    last_ns_ = now_ns;
    own_allocations += testing::ThreadAllocationCount() - before;
  }
  drivers::VirtualCanBus& bus_;
  sim_hil::DriveEmulatorSet drives;
  std::int64_t last_ns_ = 0;
  std::uint64_t own_allocations = 0;
};

// A home pose with the tool 0.3 m above the table at (0.45, 0), pointing down.
drivers::JointVector Home(const drivers::Ur5eKinematics& k) {
  drivers::JointVector q_ref;
  q_ref << 0.0, -1.6, 1.6, -1.57, -1.57, 0.0;
  drivers::JointVector q;
  EXPECT_TRUE(k.Inverse(drivers::Ur5eKinematics::TopDownPose({0.45, 0.0, 0.3}, 0.0), q_ref, q));
  return q;
}

// The controller's cycle in lockstep with emulated drives, stepped by the test (virtual time).
struct Rig {
  explicit Rig(const ControlConfig& control = {})
      : config(drivers::LoadDeviceConfig(drivers::DefaultDeviceConfigPath())),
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
    ASSERT_TRUE(RunUntil([](const RobotState& s) {
      return s.arm == drivers::LifecycleState::kActive && s.gripper_state == drivers::LifecycleState::kActive;
    }, 500));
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

TEST(ControlCycle, RunsAPushMotionOnEmulatedDrivesInLockstep) {
  Rig rig;
  rig.BringUp();
  rig.SendMotion(7, {Primitive::MoveAbove(0.40, 0.05, 0.20, 0.0), Primitive::Descend(0.06), Primitive::PushLine(0.48, 0.05),
                     Primitive::Lift(0.20)});
  ASSERT_TRUE(rig.RunUntil([](const RobotState& s) { return s.command_done == 7; }, 5000));
  rig.RunUntil([](const RobotState&) { return false; }, 50);  // let the drives settle on the last set point
  const RobotState& s = rig.state.Front();
  EXPECT_NEAR(s.p_BT_m.x(), 0.48, 0.002);
  EXPECT_NEAR(s.p_BT_m.y(), 0.05, 0.002);
  EXPECT_NEAR(s.p_BT_m.z(), 0.20, 0.002);
  EXPECT_FALSE(s.setpoint_refused);
  EXPECT_FALSE(s.arm_stopped);
  EXPECT_EQ(s.fault.reason, drivers::FaultReason::kNone);
}

TEST(ControlCycle, NeverSendsASetPointThatTakesTheToolOutOfItsBox) {
  ControlConfig control;
  control.tool_box.max_m.z() = 0.35;
  Rig rig(control);
  rig.BringUp();
  // 0.45 m up is out of this box's 0.35 m: the arm stops at the box and holds.
  rig.SendMotion(1, {Primitive::Lift(0.45)});
  double highest = 0.0;
  rig.RunUntil([&](const RobotState& s) {
    highest = std::max(highest, rig.kinematics.Forward(s.q_command_rad).translation().z());
    return s.setpoint_refused;
  }, 3000);
  const RobotState refused = rig.state.Front();
  ASSERT_TRUE(refused.setpoint_refused) << "motion error " << static_cast<int>(refused.motion_error);
  EXPECT_EQ(refused.motion_error, drivers::MotionError::kNone);
  rig.RunUntil([&](const RobotState& s) {
    highest = std::max(highest, rig.kinematics.Forward(s.q_command_rad).translation().z());
    return false;
  }, 100);
  EXPECT_LE(highest, 0.35);
  EXPECT_GT(highest, 0.34);
  EXPECT_TRUE((rig.state.Front().q_command_rad - refused.q_command_rad).isZero());
  // New motion is refused until the mission holds.
  rig.SendMotion(2, {Primitive::Descend(0.2)});
  rig.Step();
  EXPECT_EQ(rig.state.Front().commands_dropped, 1u);
  rig.Send(ControlCommand::Kind::kHold);
  rig.Step();
  EXPECT_FALSE(rig.state.Front().setpoint_refused);
}

TEST(ControlCycle, AnEStopHoldsTheArmWithinOneCycleUntilReset) {
  Rig rig;
  rig.BringUp();
  rig.SendMotion(3, {Primitive::MoveAbove(0.40, -0.10, 0.25, 0.0), Primitive::PushLine(0.55, -0.10)});
  rig.RunUntil([](const RobotState&) { return false; }, 150);  // mid-motion
  const drivers::JointVector before = rig.state.Front().q_command_rad;
  rig.cycle.RequestEStop();
  rig.Step();
  EXPECT_TRUE(rig.state.Front().estop_latched);
  EXPECT_TRUE((rig.state.Front().q_command_rad - before).isZero());
  rig.RunUntil([](const RobotState&) { return false; }, 50);
  EXPECT_TRUE((rig.state.Front().q_command_rad - before).isZero());
  rig.SendMotion(4, {Primitive::Lift(0.3)});  // refused while latched
  rig.Step();
  EXPECT_EQ(rig.state.Front().commands_dropped, 1u);
  rig.Send(ControlCommand::Kind::kResetEStop);
  rig.SendMotion(5, {Primitive::Lift(0.3)});
  ASSERT_TRUE(rig.RunUntil([](const RobotState& s) { return s.command_done == 5; }, 3000));
  EXPECT_FALSE(rig.state.Front().estop_latched);
}

TEST(ControlCycle, AllocatesNothingOnTheCycleThreadAfterStart) {
  Rig rig;
  rig.BringUp();
  VirtualClock clock(TimePoint(Nanoseconds(rig.now_ns)));
  CycleConfig cc;
  cc.period = Nanoseconds(rig.config.bus.CyclePeriodNs());
  cc.realtime.fifo_priority = 0;
  // Counts the cycle thread's allocations from its 100th cycle to its 1100th, the plant's apart.
  struct Counting final : CycleTask {
    ControlCycle* inner;
    EmulatedDrives* plant;
    std::atomic<int> n{0};
    std::uint64_t at_100 = 0, at_1100 = 0, plant_at_100 = 0, plant_at_1100 = 0;
    void Cycle(const CycleTiming& t) override {
      if (n == 100) at_100 = testing::ThreadAllocationCount(), plant_at_100 = plant->own_allocations;
      if (n == 1100) at_1100 = testing::ThreadAllocationCount(), plant_at_1100 = plant->own_allocations;
      inner->Cycle(t);
      n.fetch_add(1, std::memory_order_release);
    }
  } counting;
  counting.inner = &rig.cycle;
  counting.plant = &rig.plant;
  rig.SendMotion(9, {Primitive::MoveAbove(0.40, 0.10, 0.25, 0.5), Primitive::Descend(0.08), Primitive::PushLine(0.52, 0.10),
                     Primitive::Lift(0.25), Primitive::OpenGripper(60.0), Primitive::CloseGripper(40.0)});
  CycleThread thread(clock, cc);
  thread.Start(counting);
  while (counting.n.load(std::memory_order_acquire) < 1101) std::this_thread::yield();
  thread.Stop();
  EXPECT_EQ((counting.at_1100 - counting.at_100) - (counting.plant_at_1100 - counting.plant_at_100), 0u);
}

}  // namespace
}  // namespace foresight::rt
