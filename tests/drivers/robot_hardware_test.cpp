#include "foresight/drivers/robot_hardware.hpp"

#include "alloc_counter.hpp"
#include "foresight/drivers/motion.hpp"
#include "foresight/drivers/udp_can_transport.hpp"
#include "test_files.hpp"
#include "virtual_rig.hpp"

#include <gtest/gtest.h>

#include <cmath>

namespace foresight::drivers {
namespace {

using testing::VirtualRig;

sim_hil::DriveEmulatorOptions StartPose() {
  sim_hil::DriveEmulatorOptions o;
  o.initial_joint_rad = {0.1, -1.8, 1.7, -1.4, -1.57, 0.2};
  o.initial_opening_mm = 85.0;
  return o;
}

JointVector StartJoints() {
  JointVector q;
  q << 0.1, -1.8, 1.7, -1.4, -1.57, 0.2;
  return q;
}

// Runs a motion generator on the rig until it is idle; records the commanded set points.
struct MotionRun {
  explicit MotionRun(VirtualRig& rig)
      : rig_(rig),
        kinematics(rig.config.arm.tool_length_m),
        generator(kinematics, MotionLimitsFromConfig(rig.config), rig.hardware.cycle_period_s()) {
    generator.Reset(rig.hardware.arm_commanded_rad());
  }
  // One cycle: read, step the motion when the arm runs, write. Returns the arm's commanded set point.
  JointVector Cycle() {
    rig_.Read();
    if (rig_.hardware.arm_state() == LifecycleState::kActive) {
      const MotionOutput out = generator.Step(rig_.hardware.gripper_status().moving);
      rig_.hardware.SetArmTargets(out.q_rad);
      if (out.gripper_command) rig_.hardware.CommandGripper(out.opening_mm, out.closing ? out.force_n : 50.0);
    }
    JointVector q = rig_.hardware.arm_commanded_rad();
    rig_.WriteAndRun();
    return q;
  }
  VirtualRig& rig_;
  Ur5eKinematics kinematics;
  MotionGenerator generator;
};

double MaxStepOverLimit(const JointVector& from, const JointVector& to, const VirtualRig& rig) {
  double worst = 0.0;
  for (int j = 0; j < 6; ++j) {
    const double limit = rig.config.nodes[static_cast<std::size_t>(rig.config.AxisNode(j))].axis.max_velocity_rad_s *
                         rig.hardware.cycle_period_s();
    worst = std::max(worst, std::abs(to[j] - from[j]) / limit);
  }
  return worst;
}

TEST(RobotHardware, BringUpCopiesActualIntoTargetSoNothingMoves) {
  VirtualRig rig(StartPose());
  EXPECT_EQ(rig.hardware.arm_state(), LifecycleState::kUnconfigured);
  ASSERT_TRUE(rig.BringUp());
  EXPECT_TRUE(rig.AllIn(LifecycleState::kActive));
  for (int i = 0; i < 6; ++i) {
    EXPECT_NEAR(rig.drives.drive(rig.config.AxisNode(i)).position(), StartJoints()[i], 1e-5) << i;
  }
  EXPECT_LT((rig.hardware.arm_commanded_rad() - StartJoints()).cwiseAbs().maxCoeff(), 1e-5);
  EXPECT_EQ(rig.hardware.first_fault().reason, FaultReason::kNone);
  rig.Run(50);
  EXPECT_LT((rig.hardware.arm_positions_rad() - StartJoints()).cwiseAbs().maxCoeff(), 1e-5);
}

TEST(RobotHardware, CommandsAreRejectedUnlessActive) {
  VirtualRig rig(StartPose());
  EXPECT_FALSE(rig.hardware.SetArmTargets(StartJoints()));
  EXPECT_FALSE(rig.hardware.CommandGripper(10.0, 50.0));
  rig.hardware.Configure(rig.now_ns);
  for (int i = 0; i < 100 && !rig.AllIn(LifecycleState::kInactive); ++i) rig.Cycle();
  ASSERT_TRUE(rig.AllIn(LifecycleState::kInactive));
  EXPECT_FALSE(rig.hardware.SetArmTargets(StartJoints()));
  rig.hardware.Activate();
  for (int i = 0; i < 20 && rig.hardware.arm_state() != LifecycleState::kActive; ++i) rig.Cycle();
  EXPECT_TRUE(rig.hardware.SetArmTargets(rig.hardware.arm_commanded_rad()));
  rig.hardware.Deactivate();
  for (int i = 0; i < 20 && !rig.AllIn(LifecycleState::kInactive); ++i) rig.Cycle();
  EXPECT_TRUE(rig.AllIn(LifecycleState::kInactive));
  EXPECT_FALSE(rig.hardware.SetArmTargets(rig.hardware.arm_commanded_rad()));
}

TEST(RobotHardware, EmulatedArmReachesAJointTarget) {
  VirtualRig rig(StartPose());
  ASSERT_TRUE(rig.BringUp());
  MotionRun run(rig);
  JointVector goal = StartJoints();
  goal << 0.8, -1.2, 1.2, -1.6, -1.2, -0.4;
  run.generator.Enqueue(Primitive::MoveJoints(goal));
  for (int i = 0; i < 1000 && !run.generator.idle(); ++i) run.Cycle();
  rig.Run(50);
  EXPECT_LT((rig.hardware.arm_positions_rad() - goal).cwiseAbs().maxCoeff(), 1e-4);
  EXPECT_EQ(rig.hardware.first_fault().reason, FaultReason::kNone);
}

TEST(RobotHardware, HeartbeatLossStopsTheArmWithinThreePeriods) {
  VirtualRig rig(StartPose());
  ASSERT_TRUE(rig.BringUp());
  rig.drives.drive(2).SetHeartbeatMuted(true);
  const std::int64_t since = rig.now_ns;
  while (rig.hardware.arm_state() != LifecycleState::kError && rig.now_ns < since + 1'000'000'000) rig.Cycle();
  EXPECT_LT(rig.now_ns - since, 300'000'000);
  EXPECT_EQ(rig.hardware.first_fault().reason, FaultReason::kHeartbeatLost);
  EXPECT_EQ(rig.hardware.DescribeFault(rig.hardware.first_fault()),
            "node 3 'elbow': heartbeat lost (silent for more than 250 ms)");
  EXPECT_EQ(rig.hardware.DescribeFault(rig.hardware.node_fault(0)),
            "node 1 'shoulder_pan': holding: node 3 'elbow' failed");
}

TEST(RobotHardware, SilentNodeTripsTheTpdoWatchdog) {
  VirtualRig rig(StartPose());
  ASSERT_TRUE(rig.BringUp());
  rig.drives.drive(5).SetSilent(true);
  rig.Run(CanopenMaster::kPdoTimeoutCycles + 2);
  EXPECT_EQ(rig.hardware.first_fault().reason, FaultReason::kPdoTimeout);
  EXPECT_EQ(rig.hardware.DescribeFault(rig.hardware.first_fault()), "node 6 'wrist_3': no TPDO for 25 cycles");
}

TEST(RobotHardware, EmergencyStopsEveryAxisWithoutAJumpAndRecovers) {
  VirtualRig rig(StartPose());
  ASSERT_TRUE(rig.BringUp());
  MotionRun run(rig);
  JointVector goal = StartJoints();
  goal[0] += 1.0;
  goal[3] += 0.8;
  run.generator.Enqueue(Primitive::MoveJoints(goal));
  for (int i = 0; i < 60; ++i) run.Cycle();
  // Joint 1 faults mid-motion.
  rig.drives.drive(1).InjectFault(0x2310);
  JointVector last = run.Cycle();
  for (int i = 0; i < 5; ++i) last = run.Cycle();
  ASSERT_EQ(rig.hardware.arm_state(), LifecycleState::kError);
  EXPECT_EQ(rig.hardware.DescribeFault(rig.hardware.first_fault()),
            "node 2 'shoulder_lift': emergency 0x2310 (current)");
  // From here on every healthy axis holds its set point, and the drives settle on it.
  const JointVector held = rig.hardware.arm_commanded_rad();
  for (int i = 0; i < 100; ++i) {
    const JointVector q = run.Cycle();
    for (int j : {0, 2, 3, 4, 5}) ASSERT_EQ(q[j], held[j]) << j;
  }
  for (int j : {0, 2, 3, 4, 5}) EXPECT_NEAR(rig.drives.drive(j).position(), held[j], 1e-4) << j;
  EXPECT_EQ(rig.drives.drive(1).state(), Cia402State::kFault);
  EXPECT_EQ(rig.drives.drive(0).state(), Cia402State::kOperationEnabled);
  EXPECT_FALSE(rig.hardware.SetArmTargets(held));

  // Fault reset, configure, activate: the arm runs again from where it is.
  rig.hardware.Recover(rig.now_ns);
  for (int i = 0; i < 200 && rig.hardware.node_state(1) != LifecycleState::kInactive; ++i) rig.Cycle();
  ASSERT_EQ(rig.hardware.node_state(1), LifecycleState::kInactive);
  rig.hardware.Activate();
  for (int i = 0; i < 50 && rig.hardware.arm_state() != LifecycleState::kActive; ++i) rig.Cycle();
  ASSERT_EQ(rig.hardware.arm_state(), LifecycleState::kActive);
  EXPECT_EQ(rig.hardware.first_fault().reason, FaultReason::kNone);
  EXPECT_NEAR(rig.hardware.arm_commanded_rad()[1], rig.drives.drive(1).position(), 1e-5);
  run.generator.Reset(rig.hardware.arm_commanded_rad());
  run.generator.Enqueue(Primitive::MoveJoints(goal));
  for (int i = 0; i < 1000 && !run.generator.idle(); ++i) run.Cycle();
  rig.Run(50);
  EXPECT_LT((rig.hardware.arm_positions_rad() - goal).cwiseAbs().maxCoeff(), 1e-4);
}

TEST(RobotHardware, SetPointJumpIsRejectedAndTheArmHolds) {
  VirtualRig rig(StartPose());
  ASSERT_TRUE(rig.BringUp());
  rig.Read();
  JointVector jump = rig.hardware.arm_commanded_rad();
  jump[2] += 0.3;
  EXPECT_FALSE(rig.hardware.SetArmTargets(jump));
  EXPECT_TRUE(rig.hardware.arm_stopped());
  EXPECT_EQ(rig.hardware.DescribeFault(rig.hardware.first_fault()),
            "arm: set point jump on joint 2 (rejected, arm holding)");
  EXPECT_LT((rig.hardware.arm_commanded_rad() - StartJoints()).cwiseAbs().maxCoeff(), 1e-5);
  rig.WriteAndRun();
  rig.Run(20);
  EXPECT_EQ(rig.hardware.arm_state(), LifecycleState::kError);
  // Recover with every device healthy: the arm is released at once.
  rig.hardware.Recover(rig.now_ns);
  rig.Run(2);
  EXPECT_EQ(rig.hardware.arm_state(), LifecycleState::kActive);
}

TEST(RobotHardware, TenPercentFrameLossKeepsTrackingOrHaltsSafely) {
  int tracked_runs = 0;
  int halted_runs = 0;
  for (std::uint64_t seed : {1, 2, 3, 4, 5, 6}) {
    VirtualRig rig(StartPose(), seed);
    ASSERT_TRUE(rig.BringUp());
    rig.bus.SetFaults({0.10, 0.0, 0.0, 0});
    MotionRun run(rig);
    JointVector goal;
    goal << 0.9, -1.3, 1.3, -1.2, -1.3, -0.5;
    run.generator.Enqueue(Primitive::MoveJoints(goal));
    JointVector previous = rig.hardware.arm_commanded_rad();
    std::array<double, 6> previous_drive{};
    for (int j = 0; j < 6; ++j) previous_drive[static_cast<std::size_t>(j)] = rig.drives.drive(j).position();
    for (int i = 0; i < 1200; ++i) {
      const JointVector q = run.Cycle();
      // Never a jump: neither in what we command nor in what the drives do.
      ASSERT_LE(MaxStepOverLimit(previous, q, rig), 1.0 + 1e-9) << "seed " << seed << " cycle " << i;
      for (int j = 0; j < 6; ++j) {
        const double p = rig.drives.drive(j).position();
        ASSERT_LE(std::abs(p - previous_drive[static_cast<std::size_t>(j)]),
                  1.25 * rig.config.nodes[static_cast<std::size_t>(j)].axis.max_velocity_rad_s * 0.004 + 1e-9);
        previous_drive[static_cast<std::size_t>(j)] = p;
      }
      previous = q;
    }
    const bool tracked = (rig.hardware.arm_positions_rad() - goal).cwiseAbs().maxCoeff() < 1e-3;
    const bool halted = rig.hardware.arm_stopped() && rig.hardware.first_fault().reason != FaultReason::kNone;
    EXPECT_TRUE(tracked || halted) << "seed " << seed;
    tracked_runs += tracked ? 1 : 0;
    halted_runs += halted ? 1 : 0;
  }
  // Both outcomes occur over these seeds, so both paths were checked for jumps.
  EXPECT_GT(tracked_runs, 0);
  EXPECT_GT(halted_runs, 0);
}

TEST(RobotHardware, BusOffStopsSafelyReportsAndRecovers) {
  VirtualRig rig(StartPose());
  ASSERT_TRUE(rig.BringUp());
  MotionRun run(rig);
  JointVector goal = StartJoints();
  goal[0] += 0.5;
  run.generator.Enqueue(Primitive::MoveJoints(goal));
  for (int i = 0; i < 40; ++i) run.Cycle();
  rig.bus.SetBusOff(true);
  EXPECT_EQ(rig.Read(), HardwareStatus::kError);
  EXPECT_EQ(rig.hardware.first_fault().reason, FaultReason::kBusOff);
  EXPECT_EQ(rig.hardware.DescribeFault(rig.hardware.first_fault()), "bus: bus-off");
  rig.WriteAndRun();
  std::array<double, 6> at_bus_off{};
  std::array<double, 6> last_target{};
  for (int j = 0; j < 6; ++j) {
    at_bus_off[static_cast<std::size_t>(j)] = rig.drives.drive(j).position();
    last_target[static_cast<std::size_t>(j)] = rig.drives.drive(j).target();
  }
  rig.Run(100);
  // No set point reaches the drives any more: each closes in on the last one it had, a few
  // milliseconds of motion away (the position loop's lag), until the controller's heartbeat has
  // been silent for the consumer time; then it quick-stops where it is and stays there.
  for (int j = 0; j < 6; ++j) {
    const auto k = static_cast<std::size_t>(j);
    EXPECT_NEAR(rig.drives.drive(j).position(), last_target[k], 1e-3) << j;
    EXPECT_LT(std::abs(last_target[k] - at_bus_off[k]), 0.05) << j;
    EXPECT_EQ(rig.drives.drive(j).state(), drivers::Cia402State::kQuickStopActive) << j;
  }
  EXPECT_GT(rig.hardware.master().counters().send_failures, 0u);

  rig.bus.SetBusOff(false);
  rig.Run(2);
  rig.hardware.Recover(rig.now_ns);
  for (int i = 0; i < 300 && !rig.AllIn(LifecycleState::kInactive); ++i) rig.Cycle();
  ASSERT_TRUE(rig.AllIn(LifecycleState::kInactive));
  rig.hardware.Activate();
  for (int i = 0; i < 50 && rig.hardware.arm_state() != LifecycleState::kActive; ++i) rig.Cycle();
  EXPECT_EQ(rig.hardware.arm_state(), LifecycleState::kActive);
}

TEST(RobotHardware, SdoFailuresDuringConfigureAreReported) {
  {
    VirtualRig rig(StartPose());
    rig.drives.drive(3).SetSdoMuted(true);
    rig.hardware.Configure(rig.now_ns);
    // Three tries of the first step (the SDO timeout each), then the fault.
    rig.Run(60 + 2 * 25);
    EXPECT_EQ(rig.hardware.node_state(3), LifecycleState::kError);
    EXPECT_EQ(rig.hardware.DescribeFault(rig.hardware.node_fault(3)),
              "node 4 'wrist_1': SDO step 0 failed: timeout 0x05040000 (SDO protocol timed out)");
  }
  {
    // A drive that is not what the configuration says (a gripper where an axis should be).
    DeviceConfig wrong = LoadDeviceConfig(foresight::testing::SourceConfigFile("drives.yaml"));
    VirtualRig rig(StartPose());
    wrong.nodes[0].role = NodeRole::kGripper;
    sim_hil::DriveEmulator impostor(wrong.nodes[0], StartPose());
    FrameQueue out(16);
    rig.hardware.Configure(rig.now_ns);
    rig.drives.drive(0).SetSilent(true);
    VirtualCanPort& port = rig.bus.AddPort();
    for (int i = 0; i < 60; ++i) {
      rig.Read();
      rig.hardware.Write();
      for (int k = 1; k <= 4; ++k) {
        const std::int64_t t = rig.now_ns + k * 1'000'000;
        rig.bus.AdvanceTo(t);
        rig.drives.Step(t);
        CanFrame f;
        while (port.Receive(f) == ReceiveStatus::kFrame) impostor.OnFrame(f, t, out);
        impostor.Advance(t, out);
        while (out.Pop(f)) port.Send(f);
      }
      rig.now_ns += rig.period_ns;
    }
    EXPECT_EQ(rig.hardware.DescribeFault(rig.hardware.node_fault(0)),
              "node 1 'shoulder_pan': SDO step 3 failed: aborted 0x06090030 (invalid value for parameter)");
  }
}

TEST(RobotHardware, GraspIsDetectedWhenTheFingersStopShort) {
  sim_hil::DriveEmulatorOptions options = StartPose();
  options.gripper_object_width_mm = 40.0;
  VirtualRig rig(options);
  ASSERT_TRUE(rig.BringUp());
  const int g = rig.config.GripperNode();
  ASSERT_TRUE(rig.hardware.CommandGripper(0.0, 100.0));
  for (int i = 0; i < 300 && !rig.hardware.gripper_status().grasp_detected; ++i) rig.Cycle();
  const GripperStatus& s = rig.hardware.gripper_status();
  EXPECT_TRUE(s.grasp_detected);
  EXPECT_NEAR(s.object_width_mm, 40.0, 1e-9);
  EXPECT_NEAR(s.force_n, 100.0, 0.5);  // the force limit, as max torque per mille
  EXPECT_NEAR(rig.drives.drive(g).position(), 40.0, 1e-9);

  // Opening releases; closing on nothing reaches the closure and is no grasp.
  rig.drives.drive(g).SetObjectWidth(-1.0);
  ASSERT_TRUE(rig.hardware.CommandGripper(85.0, 100.0));
  rig.Run(200);
  ASSERT_TRUE(rig.hardware.CommandGripper(0.0, 100.0));
  rig.Run(200);
  EXPECT_FALSE(rig.hardware.gripper_status().grasp_detected);
  EXPECT_TRUE(rig.hardware.gripper_status().target_reached);
  EXPECT_NEAR(rig.hardware.gripper_status().opening_mm, 0.0, 1e-9);
}

TEST(RobotHardware, NoAllocationInTheCycleAfterWarmUp) {
  VirtualRig rig(StartPose());
  ASSERT_TRUE(rig.BringUp());
  rig.bus.SetFaults({0.02, 0.0, 0.0, 0});
  MotionRun run(rig);
  run.generator.Enqueue(Primitive::MoveAbove(0.45, 0.0, 0.15, 0.0));
  run.generator.Enqueue(Primitive::Descend(0.02));
  run.generator.Enqueue(Primitive::PushLine(0.45, 0.1));
  run.generator.Enqueue(Primitive::CloseGripper(60.0));
  run.generator.Enqueue(Primitive::Lift(0.2));
  for (int i = 0; i < 20; ++i) run.Cycle();  // warm up
  const foresight::testing::AllocationGuard guard;
  for (int i = 0; i < 1500; ++i) run.Cycle();
  EXPECT_EQ(guard.count(), 0u);
  EXPECT_GT(rig.hardware.master().counters().tpdo_received, 1000u);
}

TEST(RobotHardware, RunsUnchangedOverCanOverUdp) {
  // The same hardware and emulators, each on its own UDP socket over loopback.
  const DeviceConfig config = LoadDeviceConfig(foresight::testing::SourceConfigFile("drives.yaml"));
  UdpCanOptions a;
  a.remote_port = 9;
  UdpCanTransport drive_side(a);
  UdpCanOptions b;
  b.remote_port = drive_side.local_port();
  UdpCanTransport master_side(b);
  UdpCanOptions a2 = a;
  a2.remote_port = master_side.local_port();
  UdpCanTransport drive_out(a2);
  // Drives receive on drive_side, answer through drive_out to the master.
  struct Split final : CanTransport {
    Split(CanTransport& rx, CanTransport& tx) : rx_(rx), tx_(tx) {}
    SendStatus Send(const CanFrame& f) override { return tx_.Send(f); }
    ReceiveStatus Receive(CanFrame& f) override { return rx_.Receive(f); }
    void Flush() override { tx_.Flush(); }
    const TransportStats& stats() const override { return rx_.stats(); }
    CanTransport& rx_;
    CanTransport& tx_;
  } drive_port(drive_side, drive_out);
  RobotHardware hardware(config, master_side);
  sim_hil::DriveEmulatorSet drives(config, drive_port, StartPose());
  std::int64_t now = 0;
  auto cycle = [&] {
    hardware.Read(now);
    hardware.Write();
    for (int k = 1; k <= 4; ++k) drives.Step(now + k * 1'000'000);
    now += 4'000'000;
  };
  hardware.Configure(now);
  for (int i = 0; i < 300 && hardware.arm_state() != LifecycleState::kInactive; ++i) cycle();
  hardware.Activate();
  for (int i = 0; i < 300 && hardware.arm_state() != LifecycleState::kActive; ++i) cycle();
  ASSERT_EQ(hardware.arm_state(), LifecycleState::kActive) << hardware.DescribeFault(hardware.first_fault());
  EXPECT_LT((hardware.arm_positions_rad() - StartJoints()).cwiseAbs().maxCoeff(), 1e-5);
}

}  // namespace
}  // namespace foresight::drivers

namespace foresight::drivers {
namespace {

// A position sample the axis could not have reached is set aside (the last plausible one
// stands); three in a row are an encoder fault that stops the arm.
TEST(RobotHardware, AnOutOfReachPositionSampleIsSetAsideAndARunOfThemFaultsTheAxis) {
  VirtualRig rig(StartPose());
  ASSERT_TRUE(rig.BringUp());
  const double before = rig.hardware.arm_positions_rad()[1];
  rig.drives.drive(1).JumpEncoder(0.2);
  rig.Run(1);
  rig.drives.drive(1).JumpEncoder(-0.2);
  rig.Run(3);
  EXPECT_EQ(rig.hardware.encoder_samples_set_aside(), 1u);
  EXPECT_FALSE(rig.hardware.arm_stopped());
  EXPECT_NEAR(rig.hardware.arm_positions_rad()[1], before, 1e-3);

  rig.drives.drive(1).JumpEncoder(0.2);
  rig.Run(5);
  EXPECT_TRUE(rig.hardware.arm_stopped());
  EXPECT_EQ(rig.hardware.node_fault(1).reason, FaultReason::kEncoderFault);
  EXPECT_EQ(rig.hardware.DescribeFault(rig.hardware.node_fault(1)),
            "node 2 'shoulder_lift': encoder fault: 3 position samples in a row out of the axis's reach");
}

}  // namespace
}  // namespace foresight::drivers
