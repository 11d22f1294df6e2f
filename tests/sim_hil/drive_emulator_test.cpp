#include "foresight/sim_hil/drive_emulator.hpp"
#include "test_files.hpp"

#include <gtest/gtest.h>

#include <vector>

namespace foresight::sim_hil {
namespace {

using drivers::CanFrame;
using drivers::Cia402State;
using drivers::FrameQueue;
using drivers::NmtState;

struct One {
  One()
      : config(drivers::LoadDeviceConfig(foresight::testing::SourceConfigFile("drives.yaml"))),
        drive(config.nodes[0], Options()),
        out(64) {}
  static DriveEmulatorOptions Options() {
    DriveEmulatorOptions o;
    o.initial_joint_rad[0] = 0.5;
    return o;
  }
  std::vector<CanFrame> Feed(const CanFrame& f) {
    drive.OnFrame(f, now_ns, out);
    return Take();
  }
  std::vector<CanFrame> AdvanceBy(std::int64_t dt_ns) {
    now_ns += dt_ns;
    drive.Advance(now_ns, out);
    return Take();
  }
  std::vector<CanFrame> Take() {
    std::vector<CanFrame> frames;
    CanFrame f;
    while (out.Pop(f)) frames.push_back(f);
    return frames;
  }
  // RPDO for node 1: controlword + target position (counts).
  static CanFrame Rpdo(std::uint16_t controlword, std::int32_t target) {
    drivers::DriveProcessData d;
    d.controlword = controlword;
    d.target_position = target;
    drivers::PdoMapping m;
    m.cob_id = 0x201;
    m.entry_count = 2;
    m.entries = {drivers::PdoObject::kControlword, drivers::PdoObject::kTargetPosition};
    return drivers::PackPdo(m, d);
  }
  drivers::DriveProcessData SyncAndDecode() {
    const auto frames = Feed(drivers::EncodeSync());
    drivers::DriveProcessData d;
    EXPECT_EQ(frames.size(), 1u);
    if (!frames.empty()) {
      EXPECT_TRUE(drivers::UnpackPdo(config.nodes[0].tpdos[0], frames[0], d));
    }
    return d;
  }
  void Enable() {
    AdvanceBy(1'000'000);  // self test: not ready -> switch on disabled
    Feed(drivers::EncodeNmt(drivers::NmtCommand::kStart, 1));
    const auto actual = static_cast<std::int32_t>(drive.position() * 100000.0);
    for (std::uint16_t cw :
         {drivers::controlword::kShutdown, drivers::controlword::kSwitchOn, drivers::controlword::kEnableOperation}) {
      Feed(Rpdo(cw, actual));
      Feed(drivers::EncodeSync());
    }
  }
  drivers::DeviceConfig config;
  DriveEmulator drive;
  FrameQueue out;
  std::int64_t now_ns = 0;
};

TEST(DriveEmulator, BootsIntoPreOperationalAndProducesHeartbeats) {
  One d;
  auto frames = d.AdvanceBy(0);
  ASSERT_EQ(frames.size(), 1u);
  EXPECT_EQ(frames[0], drivers::EncodeHeartbeat(1, NmtState::kBootUp));
  EXPECT_TRUE(d.AdvanceBy(50'000'000).empty());
  frames = d.AdvanceBy(50'000'000);
  ASSERT_EQ(frames.size(), 1u);
  EXPECT_EQ(frames[0], drivers::EncodeHeartbeat(1, NmtState::kPreOperational));
}

TEST(DriveEmulator, ServesItsObjectDictionary) {
  One d;
  d.AdvanceBy(0);
  auto reply = d.Feed(drivers::EncodeSdoUploadRequest(1, 0x1000, 0));
  ASSERT_EQ(reply.size(), 1u);
  EXPECT_EQ(reply[0], drivers::EncodeSdoUploadResponse(1, 0x1000, 0, 0x00020192, 4));
  reply = d.Feed(drivers::EncodeSdoDownloadRequest(1, 0x1017, 0, 20, 2));
  EXPECT_EQ(reply[0], drivers::EncodeSdoDownloadResponse(1, 0x1017, 0));
  EXPECT_EQ(d.Feed(drivers::EncodeSdoDownloadRequest(1, 0x6041, 0, 1, 2))[0],
            drivers::EncodeSdoAbort(0x581, 0x6041, 0, drivers::kSdoAbortReadOnly));
  EXPECT_EQ(d.Feed(drivers::EncodeSdoUploadRequest(1, 0x2000, 0))[0],
            drivers::EncodeSdoAbort(0x581, 0x2000, 0, drivers::kSdoAbortNoObject));
  EXPECT_EQ(d.Feed(drivers::EncodeSdoDownloadRequest(1, 0x1017, 0, 20, 4))[0],
            drivers::EncodeSdoAbort(0x581, 0x1017, 0, drivers::kSdoAbortLengthMismatch));
  EXPECT_EQ(d.Feed(drivers::EncodeSdoDownloadRequest(1, 0x6060, 0, 1, 1))[0],
            drivers::EncodeSdoAbort(0x581, 0x6060, 0, drivers::kSdoAbortValueRange));
  EXPECT_TRUE(d.Feed(drivers::EncodeSdoUploadRequest(2, 0x1000, 0)).empty());  // another node's
}

TEST(DriveEmulator, TpdosOnlyOnSyncWhenOperational) {
  One d;
  d.AdvanceBy(0);
  EXPECT_TRUE(d.Feed(drivers::EncodeSync()).empty());
  d.Feed(drivers::EncodeNmt(drivers::NmtCommand::kStart, 0));
  EXPECT_EQ(d.drive.nmt_state(), NmtState::kOperational);
  d.AdvanceBy(1'000'000);
  const auto fb = d.SyncAndDecode();
  EXPECT_EQ(drivers::DecodeStatusword(fb.statusword), Cia402State::kSwitchOnDisabled);
  EXPECT_EQ(fb.position_actual, 50000);
}

TEST(DriveEmulator, AppliesRpdoTargetsAtSyncAndFollowsFirstOrder) {
  One d;
  d.AdvanceBy(0);
  d.Enable();
  EXPECT_EQ(d.drive.state(), Cia402State::kOperationEnabled);
  d.Feed(One::Rpdo(drivers::controlword::kEnableOperation, 51000));
  EXPECT_DOUBLE_EQ(d.drive.target(), 0.5);  // not before the SYNC
  d.Feed(drivers::EncodeSync());
  EXPECT_DOUBLE_EQ(d.drive.target(), 0.51);
  for (int i = 0; i < 100; ++i) d.AdvanceBy(1'000'000);
  EXPECT_NEAR(d.drive.position(), 0.51, 1e-4);
}

TEST(DriveEmulator, FollowingErrorFaultsWithAnEmergency) {
  One d;
  d.AdvanceBy(0);
  d.Enable();
  d.Feed(One::Rpdo(drivers::controlword::kEnableOperation, 90000));  // 0.4 rad away: more than 0.1
  d.Feed(drivers::EncodeSync());
  const auto frames = d.AdvanceBy(1'000'000);
  EXPECT_EQ(d.drive.state(), Cia402State::kFault);
  ASSERT_FALSE(frames.empty());
  const auto emcy = drivers::DecodeEmergency(frames[0]);
  ASSERT_TRUE(emcy.has_value());
  EXPECT_EQ(emcy->error_code, 0x8611);
  // A fault reset edge clears it and announces the reset.
  d.Feed(One::Rpdo(drivers::controlword::kFaultReset, 0));
  d.Feed(drivers::EncodeSync());
  EXPECT_EQ(d.drive.state(), Cia402State::kSwitchOnDisabled);
  const auto reset = drivers::DecodeEmergency(d.AdvanceBy(1'000'000).at(0));
  ASSERT_TRUE(reset.has_value());
  EXPECT_EQ(reset->error_code, 0x0000);
}

TEST(DriveEmulator, SilentNodeSendsNothing) {
  One d;
  d.AdvanceBy(0);
  d.drive.SetSilent(true);
  EXPECT_TRUE(d.AdvanceBy(200'000'000).empty());
  EXPECT_TRUE(d.Feed(drivers::EncodeSdoUploadRequest(1, 0x1000, 0)).empty());
}

}  // namespace
}  // namespace foresight::sim_hil
