#include "foresight/rt/control_cycle.hpp"

#include "alloc_counter.hpp"
#include "lockstep_rig.hpp"

#include <gtest/gtest.h>

#include <thread>

namespace foresight::rt {
namespace {

using drivers::Primitive;
using testing::EmulatedDrives;
using testing::Rig;

TEST(ControlCycle, RunsAPushMotionOnEmulatedDrivesInLockstep) {
  Rig rig;
  rig.BringUp();
  rig.SendMotion(7, {Primitive::MoveAbove(0.40, 0.05, 0.20, 0.0), Primitive::Descend(0.06),
                     Primitive::PushLine(0.48, 0.05), Primitive::Lift(0.20)});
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
  rig.RunUntil(
      [&](const RobotState& s) {
        highest = std::max(highest, rig.kinematics.Forward(s.q_command_rad).translation().z());
        return s.setpoint_refused;
      },
      3000);
  const RobotState refused = rig.state.Front();
  ASSERT_TRUE(refused.setpoint_refused) << "motion error " << static_cast<int>(refused.motion_error);
  EXPECT_EQ(refused.motion_error, drivers::MotionError::kNone);
  rig.RunUntil(
      [&](const RobotState& s) {
        highest = std::max(highest, rig.kinematics.Forward(s.q_command_rad).translation().z());
        return false;
      },
      100);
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

TEST(ControlCycle, AnEStopQuickStopsEveryDriveWithinOneCycleUntilReset) {
  Rig rig;
  rig.BringUp();
  rig.SendMotion(3, {Primitive::MoveAbove(0.40, -0.10, 0.25, 0.0), Primitive::PushLine(0.55, -0.10)});
  rig.RunUntil([](const RobotState&) { return false; }, 150);  // mid-motion
  const drivers::JointVector before = rig.state.Front().q_command_rad;
  rig.cycle.RequestEStop();
  rig.Step();
  EXPECT_TRUE(rig.state.Front().estop_latched);
  EXPECT_TRUE((rig.state.Front().q_command_rad - before).isZero());
  // The quick-stop controlword went out in that cycle's Write: every drive applied it at its SYNC.
  for (int i = 0; i < rig.plant.drives.size(); ++i) {
    EXPECT_EQ(rig.plant.drives.drive(i).state(), drivers::Cia402State::kQuickStopActive) << i;
  }
  // Stopped where the quick stop caught them, for as long as it is latched.
  const drivers::JointVector stopped = rig.plant.JointPositions();
  rig.RunUntil([](const RobotState&) { return false; }, 50);
  EXPECT_EQ(rig.plant.JointPositions(), stopped);
  rig.SendMotion(4, {Primitive::Lift(0.3)});  // refused while latched
  rig.Step();
  EXPECT_EQ(rig.state.Front().commands_dropped, 1u);
  rig.Send(ControlCommand::Kind::kResetEStop);
  rig.SendMotion(5, {Primitive::Lift(0.3)});
  ASSERT_TRUE(rig.RunUntil([](const RobotState& s) { return s.command_done == 5; }, 3000));
  EXPECT_FALSE(rig.state.Front().estop_latched);
  for (int i = 0; i < rig.plant.drives.size(); ++i) {
    EXPECT_EQ(rig.plant.drives.drive(i).state(), drivers::Cia402State::kOperationEnabled) << i;
  }
  EXPECT_NEAR(rig.state.Front().p_BT_m.z(), 0.3, 0.002);
}

TEST(ControlCycle, HoldsTheLockstepClockExactlyAtTheEventsTheMissionWaitsFor) {
  Rig rig;
  VirtualClock clock;
  rig.cycle.SetLockstepClock(&clock);
  // Idle cycles change nothing the mission waits for: time runs on.
  for (int k = 0; k < 20; ++k) rig.Step();
  EXPECT_FALSE(clock.held());
  rig.BringUp();  // lifecycle transitions
  EXPECT_TRUE(clock.held());
  clock.Hold(false);
  rig.SendMotion(3, {Primitive::Lift(0.32)});
  int held_at = -1;
  for (int k = 0; k < 2000 && held_at < 0; ++k) {
    rig.Step();
    if (clock.held()) held_at = k;
  }
  // The first hold is the cycle that reported the motion done, and it is in the state published.
  ASSERT_GE(held_at, 1);
  EXPECT_EQ(rig.state.Front().command_done, 3u);
}

TEST(ControlCycle, AControllerKilledMidPushLeavesEveryDriveQuickStoppedOnHeartbeatLoss) {
  Rig rig;
  rig.BringUp();
  rig.SendMotion(1, {Primitive::MoveAbove(0.40, 0.05, 0.20, 0.0), Primitive::PushLine(0.55, 0.05)});
  for (int k = 0; k < 150; ++k) rig.Step();
  ASSERT_EQ(rig.state.Front().motion, drivers::MotionStatus::kMoving);
  // kill -9: no more cycles, so no SYNC, no set points and no heartbeat; the drives go on.
  const std::int64_t killed = rig.now_ns;
  auto states = [&](drivers::Cia402State wanted) {
    int n = 0;
    for (int i = 0; i < rig.plant.drives.size(); ++i) n += rig.plant.drives.drive(i).state() == wanted ? 1 : 0;
    return n;
  };
  for (std::int64_t t = killed; t <= killed + 60'000'000; t += 1'000'000) rig.plant.AdvanceTo(t);
  EXPECT_EQ(states(drivers::Cia402State::kOperationEnabled), rig.plant.drives.size());  // within the consumer time
  for (std::int64_t t = killed + 60'000'000; t <= killed + 200'000'000; t += 1'000'000) rig.plant.AdvanceTo(t);
  EXPECT_EQ(states(drivers::Cia402State::kQuickStopActive), rig.plant.drives.size());
  // Stopped: nothing moves any more.
  const drivers::JointVector q = rig.plant.JointPositions();
  for (std::int64_t t = killed + 200'000'000; t <= killed + 400'000'000; t += 1'000'000) rig.plant.AdvanceTo(t);
  EXPECT_EQ(rig.plant.JointPositions(), q);
}

TEST(ControlCycle, AnEStopFrameOnTheBusLatchesTheEStopInTheCycleThatReadsIt) {
  Rig rig;
  rig.hardware.WatchEStopId(0x010);
  EXPECT_THROW(rig.hardware.WatchEStopId(0x181), std::invalid_argument);  // a drive's TPDO
  drivers::VirtualCanPort& button = rig.bus.AddPort();
  rig.BringUp();
  rig.SendMotion(3, {Primitive::MoveAbove(0.40, -0.10, 0.25, 0.0)});
  rig.RunUntil([](const RobotState&) { return false; }, 50);
  drivers::CanFrame f;
  f.id = 0x010;
  f.dlc = 1;
  ASSERT_EQ(button.Send(f), drivers::SendStatus::kSent);
  rig.Step();  // the frame is on the wire during this period, delivered by its end
  EXPECT_FALSE(rig.state.Front().estop_latched);
  rig.Step();
  EXPECT_TRUE(rig.state.Front().estop_latched);
  EXPECT_EQ(rig.plant.drives.drive(0).state(), drivers::Cia402State::kQuickStopActive);
  const drivers::JointVector stopped = rig.plant.JointPositions();
  rig.RunUntil([](const RobotState&) { return false; }, 50);
  EXPECT_EQ(rig.plant.JointPositions(), stopped);
  EXPECT_TRUE(rig.state.Front().estop_latched);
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
  // With the latency histograms and a trace ring, as `foresight run --profile` runs it.
  ControllerProfile profile(rig.config.bus.CyclePeriodNs(), 200.0, /*trace=*/true);
  rig.cycle.SetProfile(&profile, nullptr);
  rig.SendMotion(
      9, {Primitive::MoveAbove(0.40, 0.10, 0.25, 0.5), Primitive::Descend(0.08), Primitive::PushLine(0.52, 0.10),
          Primitive::Lift(0.25), Primitive::OpenGripper(60.0), Primitive::CloseGripper(40.0)});
  CycleThread thread(clock, cc);
  thread.Start(counting);
  while (counting.n.load(std::memory_order_acquire) < 1101) std::this_thread::yield();
  thread.Stop();
  EXPECT_EQ((counting.at_1100 - counting.at_100) - (counting.plant_at_1100 - counting.plant_at_100), 0u);
  EXPECT_GE(profile.cycle_compute.Snapshot().count, 1100u);
  EXPECT_GE(profile.cycle_wakeup.Snapshot().count, 1100u);
  TraceRecord first;
  ASSERT_TRUE(profile.cycle_ring->TryPop(&first));
  EXPECT_STREQ(first.name, "cycle");
}

}  // namespace
}  // namespace foresight::rt
