#include "foresight/drivers/canopen_master.hpp"

#include "foresight/drivers/virtual_can_bus.hpp"
#include "foresight/sim_hil/drive_emulator.hpp"
#include "test_files.hpp"

#include <gtest/gtest.h>

namespace foresight::drivers {
namespace {

// The master and the emulators on a virtual bus, plus a spare port to inject frames.
struct MasterRig {
  MasterRig()
      : config(LoadDeviceConfig(foresight::testing::SourceConfigFile("drives.yaml"))),
        master_port(bus.AddPort()),
        drive_port(bus.AddPort()),
        spy(bus.AddPort()),
        master(config, master_port),
        drives(config, drive_port) {}
  void Cycle() {
    master.ProcessInputs(now_ns);
    master.SendOutputs();
    for (int k = 1; k <= 4; ++k) {
      bus.AdvanceTo(now_ns + k * 1'000'000);
      drives.Step(now_ns + k * 1'000'000);
    }
    now_ns += 4'000'000;
  }
  void Run(int cycles) {
    for (int i = 0; i < cycles; ++i) Cycle();
  }
  DeviceConfig config;
  VirtualCanBus bus;
  VirtualCanPort& master_port;
  VirtualCanPort& drive_port;
  VirtualCanPort& spy;
  CanopenMaster master;
  sim_hil::DriveEmulatorSet drives;
  std::int64_t now_ns = 0;
};

TEST(CanopenMaster, HeartbeatLossIsAFaultWithinThreeHeartbeatPeriods) {
  MasterRig r;
  r.Run(10);
  r.master.ArmHeartbeat(2, r.now_ns);
  r.Run(100);
  EXPECT_EQ(r.master.status(2).faults, 0u);
  EXPECT_TRUE(r.master.status(2).heartbeat_seen);
  r.drives.drive(2).SetSilent(true);
  const std::int64_t silent_since = r.now_ns;
  while ((r.master.status(2).faults & node_fault::kHeartbeatLost) == 0 && r.now_ns < silent_since + 1'000'000'000)
    r.Cycle();
  const std::int64_t detected_after = r.now_ns - silent_since;
  EXPECT_LT(detected_after, 3 * 100'000'000);
  EXPECT_GT(detected_after, 150'000'000);  // and not on a single late frame
  EXPECT_EQ(r.master.status(1).faults, 0u);
}

TEST(CanopenMaster, EmergencyIsDecodedAndFaultsTheNode) {
  MasterRig r;
  r.Run(5);
  r.drives.drive(4).InjectFault(0x4310);
  r.Run(2);
  const NodeStatus& s = r.master.status(4);
  EXPECT_NE(s.faults & node_fault::kEmergency, 0u);
  EXPECT_EQ(s.last_emcy.error_code, 0x4310);
  EXPECT_EQ(s.last_emcy.error_register, 0x01);
  EXPECT_EQ(r.master.counters().emergencies, 1u);
}

TEST(CanopenMaster, UnknownIdsAndBadLengthsAreCountedAndIgnored) {
  MasterRig r;
  r.Run(3);
  const DriveProcessData before = r.master.data(0);
  const auto base = r.master.counters();
  r.spy.Send(MakeFrame(0x555, {1, 2, 3}));     // nobody's id
  r.spy.Send(MakeFrame(0x181, {0x37, 0x02}));  // node 1's TPDO, 2 bytes instead of 6
  r.spy.Send(MakeFrame(0x701, {0x05, 0x00}));  // heartbeat with 2 bytes
  r.spy.Send(MakeFrame(0x081, {0x10, 0x00}));  // EMCY with 2 bytes
  CanFrame extended = MakeFrame(0x181, {1, 2, 3, 4, 5, 6});
  extended.extended = true;  // 29-bit id: not ours
  r.spy.Send(extended);
  r.Run(2);
  EXPECT_EQ(r.master.counters().unknown_id - base.unknown_id, 2u);
  EXPECT_EQ(r.master.counters().bad_length - base.bad_length, 3u);
  EXPECT_EQ(r.master.data(0).position_actual, before.position_actual);
  EXPECT_EQ(r.master.status(0).faults, 0u);
}

TEST(CanopenMaster, SdoScriptRunsAgainstTheEmulator) {
  MasterRig r;
  r.Run(2);
  r.master.AddSdoStep(0, SdoStep{0x1000, 0, 402, 4, true, 0xFFFF});
  r.master.AddSdoStep(0, SdoStep{0x1017, 0, 50, 2, false, 0});
  r.master.StartScript(0, r.now_ns);
  r.Run(5);
  EXPECT_EQ(r.master.status(0).script, ScriptState::kDone);
}

TEST(CanopenMaster, SdoAbortFromTheServerFailsTheScript) {
  MasterRig r;
  r.Run(2);
  r.master.AddSdoStep(1, SdoStep{0x6041, 0, 6, 2, false, 0});  // statusword is read-only
  r.master.StartScript(1, r.now_ns);
  r.Run(5);
  const NodeStatus& s = r.master.status(1);
  EXPECT_EQ(s.script, ScriptState::kFailed);
  EXPECT_EQ(s.sdo_status, SdoStatus::kAborted);
  EXPECT_EQ(s.sdo_abort_code, kSdoAbortReadOnly);
  EXPECT_NE(s.faults & node_fault::kSdoFailed, 0u);
}

TEST(CanopenMaster, SdoTimeoutAbortsTheServer) {
  MasterRig r;
  r.Run(2);
  r.drives.drive(3).SetSdoMuted(true);
  r.master.AddSdoStep(3, SdoStep{0x1017, 0, 100, 2, false, 0});
  r.master.StartScript(3, r.now_ns);
  bool abort_seen = false;
  // Three tries of 100 ms each (the timeout), then the step fails.
  for (int i = 0; i < 100; ++i) {
    r.Cycle();
    CanFrame f;
    while (r.spy.Receive(f) == ReceiveStatus::kFrame) {
      const auto m = DecodeSdoRequest(f);
      abort_seen = abort_seen || (m && m->kind == SdoKind::kAbort && m->node_id == 4 && m->value == kSdoAbortTimeout);
    }
  }
  EXPECT_EQ(r.master.status(3).sdo_status, SdoStatus::kTimeout);
  EXPECT_EQ(r.master.status(3).sdo_abort_code, kSdoAbortTimeout);
  EXPECT_EQ(r.master.status(3).script, ScriptState::kFailed);
  EXPECT_EQ(r.master.counters().sdo_retries, static_cast<std::uint64_t>(CanopenMaster::kSdoTries - 1));
  EXPECT_TRUE(abort_seen);
}

TEST(CanopenMaster, AnSdoStepThatGotNoAnswerIsSentAgain) {
  MasterRig r;
  r.Run(2);
  r.drives.drive(3).SetSdoMuted(true);
  r.master.AddSdoStep(3, SdoStep{0x1017, 0, 100, 2, false, 0});
  r.master.StartScript(3, r.now_ns);
  // The first request is lost (the server is back before its 100 ms timeout, too late for it);
  // the server answers the second.
  r.Run(24);
  r.drives.drive(3).SetSdoMuted(false);
  r.Run(40);
  EXPECT_EQ(r.master.status(3).script, ScriptState::kDone);
  EXPECT_EQ(r.master.counters().sdo_retries, 1u);
}

TEST(CanopenMaster, NmtCommandsReachTheNodes) {
  MasterRig r;
  r.Run(2);
  EXPECT_EQ(r.drives.drive(0).nmt_state(), NmtState::kPreOperational);
  r.master.SendNmt(NmtCommand::kStart, -1);
  r.Run(2);
  for (int i = 0; i < r.drives.size(); ++i) EXPECT_EQ(r.drives.drive(i).nmt_state(), NmtState::kOperational);
  r.master.SendNmt(NmtCommand::kStop, 5);
  r.Run(30);
  EXPECT_EQ(r.drives.drive(5).nmt_state(), NmtState::kStopped);
  EXPECT_EQ(r.master.status(5).nmt_state, NmtState::kStopped);
}

TEST(CanopenMaster, TpdosFlowOnSyncOnceOperationalAndTheWatchdogTrips) {
  MasterRig r;
  r.Run(2);
  r.master.SendNmt(NmtCommand::kStart, -1);
  for (int i = 0; i < r.master.node_count(); ++i) r.master.EnablePdos(i, true);
  r.Run(10);
  EXPECT_GE(r.master.status(6).tpdo_count, 8u);
  EXPECT_EQ(r.master.status(6).faults, 0u);
  r.master.SendNmt(NmtCommand::kEnterPreOperational, 6);
  r.Run(CanopenMaster::kPdoTimeoutCycles + 2);
  EXPECT_NE(r.master.status(6).faults & node_fault::kPdoTimeout, 0u);
}

}  // namespace
}  // namespace foresight::drivers
