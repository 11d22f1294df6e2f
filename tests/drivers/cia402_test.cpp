#include "foresight/drivers/cia402.hpp"

#include <gtest/gtest.h>

namespace foresight::drivers {
namespace {

using S = Cia402State;
namespace cw = controlword;

TEST(Cia402, DecodesEveryStatuswordState) {
  // The CiA 402 bit patterns, with unrelated bits (remote, target reached, warning) set.
  const std::uint16_t other = statusword::kRemote | statusword::kTargetReached | statusword::kWarning;
  EXPECT_EQ(DecodeStatusword(0x0000 | other), S::kNotReadyToSwitchOn);
  EXPECT_EQ(DecodeStatusword(0x0040 | other), S::kSwitchOnDisabled);
  EXPECT_EQ(DecodeStatusword(0x0021 | other), S::kReadyToSwitchOn);
  EXPECT_EQ(DecodeStatusword(0x0023 | other), S::kSwitchedOn);
  EXPECT_EQ(DecodeStatusword(0x0027 | other), S::kOperationEnabled);
  EXPECT_EQ(DecodeStatusword(0x0007 | other), S::kQuickStopActive);
  EXPECT_EQ(DecodeStatusword(0x000F | other), S::kFaultReactionActive);
  EXPECT_EQ(DecodeStatusword(0x0008 | other), S::kFault);
  // Voltage-enabled (bit 4) does not change the state.
  EXPECT_EQ(DecodeStatusword(0x0037), S::kOperationEnabled);
}

TEST(Cia402, EncodeDecodeRoundTripForEveryState) {
  for (int s = 0; s <= static_cast<int>(S::kFault); ++s) {
    const auto state = static_cast<S>(s);
    EXPECT_EQ(DecodeStatusword(EncodeStatusword(state, statusword::kRemote)), state) << Cia402StateName(state);
  }
}

struct Transition {
  S from;
  std::uint16_t controlword;
  S to;
  const char* name;
};

TEST(Cia402, DeviceTakesEveryTransition) {
  const Transition transitions[] = {
      {S::kNotReadyToSwitchOn, cw::kDisableVoltage, S::kSwitchOnDisabled, "T1"},
      {S::kSwitchOnDisabled, cw::kShutdown, S::kReadyToSwitchOn, "T2"},
      {S::kReadyToSwitchOn, cw::kSwitchOn, S::kSwitchedOn, "T3"},
      {S::kSwitchedOn, cw::kEnableOperation, S::kOperationEnabled, "T4"},
      {S::kOperationEnabled, cw::kSwitchOn, S::kSwitchedOn, "T5"},
      {S::kSwitchedOn, cw::kShutdown, S::kReadyToSwitchOn, "T6"},
      {S::kReadyToSwitchOn, cw::kDisableVoltage, S::kSwitchOnDisabled, "T7"},
      {S::kReadyToSwitchOn, cw::kQuickStop, S::kSwitchOnDisabled, "T7 quick stop"},
      {S::kOperationEnabled, cw::kShutdown, S::kReadyToSwitchOn, "T8"},
      {S::kOperationEnabled, cw::kDisableVoltage, S::kSwitchOnDisabled, "T9"},
      {S::kSwitchedOn, cw::kDisableVoltage, S::kSwitchOnDisabled, "T10"},
      {S::kOperationEnabled, cw::kQuickStop, S::kQuickStopActive, "T11"},
      {S::kQuickStopActive, cw::kDisableVoltage, S::kSwitchOnDisabled, "T12"},
      {S::kQuickStopActive, cw::kEnableOperation, S::kOperationEnabled, "T16"},
      {S::kSwitchOnDisabled, cw::kEnableOperation, S::kSwitchOnDisabled, "no skipping"},
      {S::kOperationEnabled, cw::kEnableOperation | cw::kNewSetPoint, S::kOperationEnabled, "mode bits"},
  };
  for (const Transition& t : transitions) EXPECT_EQ(NextDeviceState(t.from, t.controlword, 0), t.to) << t.name;
}

TEST(Cia402, FaultReactionEndsInFaultAndResetNeedsARisingEdge) {
  EXPECT_EQ(NextDeviceState(S::kFaultReactionActive, 0, 0, false), S::kFaultReactionActive);
  EXPECT_EQ(NextDeviceState(S::kFaultReactionActive, 0, 0, true), S::kFault);  // T14
  EXPECT_EQ(NextDeviceState(S::kFault, cw::kEnableOperation, 0), S::kFault);
  EXPECT_EQ(NextDeviceState(S::kFault, cw::kFaultReset, cw::kFaultReset), S::kFault);  // held high: no edge
  EXPECT_EQ(NextDeviceState(S::kFault, cw::kFaultReset, 0), S::kSwitchOnDisabled);     // T15
}

// The master's state machine against the device's, one controlword per cycle.
S RunAgainstDevice(Cia402Drive& drive, S device, int cycles, int* cycles_to_enable = nullptr) {
  std::uint16_t previous = 0;
  for (int i = 0; i < cycles; ++i) {
    const std::uint16_t command = drive.Update(EncodeStatusword(device));
    if (cycles_to_enable != nullptr && drive.enabled() && *cycles_to_enable < 0) *cycles_to_enable = i;
    device = NextDeviceState(device, command, previous);
    previous = command;
  }
  drive.Update(EncodeStatusword(device));
  return device;
}

TEST(Cia402Drive, EnablesInThreeStepsAndHoldsTargetUntilThen) {
  Cia402Drive drive;
  drive.SetGoal(Cia402Drive::Goal::kEnabled);
  EXPECT_TRUE(drive.hold_target());
  int cycles_to_enable = -1;
  EXPECT_EQ(RunAgainstDevice(drive, S::kSwitchOnDisabled, 10, &cycles_to_enable), S::kOperationEnabled);
  EXPECT_EQ(cycles_to_enable, 3);  // shutdown, switch on, enable operation
  EXPECT_TRUE(drive.enabled());
  EXPECT_FALSE(drive.hold_target());
}

TEST(Cia402Drive, DisablesToReadyToSwitchOn) {
  Cia402Drive drive;
  drive.SetGoal(Cia402Drive::Goal::kDisabled);
  EXPECT_EQ(RunAgainstDevice(drive, S::kOperationEnabled, 5), S::kReadyToSwitchOn);
  EXPECT_TRUE(drive.hold_target());
}

TEST(Cia402Drive, FaultStaysUntilResetThenReEnables) {
  Cia402Drive drive;
  drive.SetGoal(Cia402Drive::Goal::kEnabled);
  EXPECT_EQ(RunAgainstDevice(drive, S::kFault, 5), S::kFault);
  EXPECT_TRUE(drive.faulted());
  drive.RequestFaultReset();
  EXPECT_EQ(RunAgainstDevice(drive, S::kFault, 10), S::kOperationEnabled);
}

TEST(Cia402Drive, QuickStopIsLeftThroughSwitchOnDisabled) {
  Cia402Drive drive;
  drive.SetGoal(Cia402Drive::Goal::kEnabled);
  EXPECT_EQ(drive.Update(EncodeStatusword(S::kQuickStopActive)), cw::kDisableVoltage);
  EXPECT_EQ(RunAgainstDevice(drive, S::kQuickStopActive, 10), S::kOperationEnabled);
}

}  // namespace
}  // namespace foresight::drivers
