#include "foresight/drivers/canopen_codec.hpp"

#include <gtest/gtest.h>

namespace foresight::drivers {
namespace {

TEST(Nmt, EncodesCommandAndNode) {
  EXPECT_EQ(EncodeNmt(NmtCommand::kStart, 3), MakeFrame(0x000, {0x01, 3}));
  EXPECT_EQ(EncodeNmt(NmtCommand::kResetNode, 0), MakeFrame(0x000, {0x81, 0}));
  const auto decoded = DecodeNmt(EncodeNmt(NmtCommand::kEnterPreOperational, 5));
  ASSERT_TRUE(decoded.has_value());
  EXPECT_EQ(decoded->command, NmtCommand::kEnterPreOperational);
  EXPECT_EQ(decoded->node_id, 5);
  EXPECT_FALSE(DecodeNmt(MakeFrame(0x000, {0x55, 1})).has_value());
}

TEST(Sync, IsAnEmptyFrameOnItsId) {
  const CanFrame f = EncodeSync();
  EXPECT_EQ(f.id, 0x080u);
  EXPECT_EQ(f.dlc, 0);
}

TEST(Heartbeat, RoundTripsAndRejectsOtherLengths) {
  const CanFrame f = EncodeHeartbeat(7, NmtState::kOperational);
  EXPECT_EQ(f, MakeFrame(0x707, {0x05}));
  const auto hb = DecodeHeartbeat(f);
  ASSERT_TRUE(hb.has_value());
  EXPECT_EQ(hb->node_id, 7);
  EXPECT_EQ(hb->state, NmtState::kOperational);
  EXPECT_FALSE(DecodeHeartbeat(MakeFrame(0x707, {0x05, 0})).has_value());
  EXPECT_FALSE(DecodeHeartbeat(MakeFrame(0x707, {0x33})).has_value());
  EXPECT_STREQ(NmtStateName(NmtState::kPreOperational), "pre-operational");
}

TEST(Emergency, RoundTripsAndNamesCodes) {
  Emergency e;
  e.error_code = 0x8611;
  e.error_register = 0x21;
  e.manufacturer = {1, 2, 3, 4, 5};
  const CanFrame f = EncodeEmergency(4, e);
  EXPECT_EQ(f, MakeFrame(0x084, {0x11, 0x86, 0x21, 1, 2, 3, 4, 5}));
  const auto d = DecodeEmergency(f);
  ASSERT_TRUE(d.has_value());
  EXPECT_EQ(d->error_code, 0x8611);
  EXPECT_EQ(d->manufacturer[4], 5);
  EXPECT_FALSE(DecodeEmergency(MakeFrame(0x084, {1, 2})).has_value());
  EXPECT_STREQ(EmergencyCodeName(0x8611), "following error");
  EXPECT_STREQ(EmergencyCodeName(0x2310), "current");
  EXPECT_STREQ(EmergencyCodeName(0x4210), "temperature");
  EXPECT_STREQ(EmergencyCodeName(0xFF01), "device specific");
}

TEST(Sdo, ExpeditedDownloadCommandBytesBySize) {
  EXPECT_EQ(EncodeSdoDownloadRequest(2, 0x6060, 0, 8, 1), MakeFrame(0x602, {0x2F, 0x60, 0x60, 0, 8, 0, 0, 0}));
  EXPECT_EQ(EncodeSdoDownloadRequest(2, 0x1017, 0, 100, 2), MakeFrame(0x602, {0x2B, 0x17, 0x10, 0, 100, 0, 0, 0}));
  EXPECT_EQ(EncodeSdoDownloadRequest(2, 0x6065, 0, 0x01020304, 4), MakeFrame(0x602, {0x23, 0x65, 0x60, 0, 4, 3, 2, 1}));
  EXPECT_EQ(EncodeSdoUploadRequest(2, 0x1000, 0), MakeFrame(0x602, {0x40, 0x00, 0x10, 0, 0, 0, 0, 0}));
}

TEST(Sdo, ServerSideDecodesWhatTheClientSends) {
  const auto d = DecodeSdoRequest(EncodeSdoDownloadRequest(9, 0x6081, 0, 0xABCDEF, 4));
  ASSERT_TRUE(d.has_value());
  EXPECT_EQ(d->kind, SdoKind::kDownload);
  EXPECT_EQ(d->node_id, 9);
  EXPECT_EQ(d->index, 0x6081);
  EXPECT_EQ(d->value, 0xABCDEFu);
  EXPECT_EQ(d->size_bytes, 4);
  const auto u = DecodeSdoRequest(EncodeSdoUploadRequest(9, 0x6041, 0));
  ASSERT_TRUE(u.has_value());
  EXPECT_EQ(u->kind, SdoKind::kUpload);
  // A segmented download (e = 0) is not expedited.
  EXPECT_EQ(DecodeSdoRequest(MakeFrame(0x609, {0x21, 0, 0x10, 0, 8, 0, 0, 0}))->kind, SdoKind::kUnsupported);
}

TEST(Sdo, ResponsesDecodeWithSizesAndAborts) {
  const auto up = DecodeSdoResponse(EncodeSdoUploadResponse(3, 0x6061, 0, 0xF8, 1));
  ASSERT_TRUE(up.has_value());
  EXPECT_EQ(up->kind, SdoKind::kUpload);
  EXPECT_EQ(up->size_bytes, 1);
  EXPECT_EQ(up->value, 0xF8u);
  EXPECT_EQ(DecodeSdoResponse(EncodeSdoDownloadResponse(3, 0x1017, 0))->kind, SdoKind::kDownload);
  const auto abort = DecodeSdoResponse(EncodeSdoAbort(0x583, 0x1234, 1, kSdoAbortNoObject));
  ASSERT_TRUE(abort.has_value());
  EXPECT_EQ(abort->kind, SdoKind::kAbort);
  EXPECT_EQ(abort->value, 0x06020000u);
  EXPECT_EQ(abort->index, 0x1234);
  EXPECT_EQ(abort->subindex, 1);
  EXPECT_FALSE(DecodeSdoResponse(MakeFrame(0x583, {0x60})).has_value());
  EXPECT_STREQ(SdoAbortText(kSdoAbortNoObject), "object does not exist in the object dictionary");
  EXPECT_STREQ(SdoAbortText(0x05040000), "SDO protocol timed out");
  EXPECT_STREQ(SdoAbortText(0x12345678), "unknown abort code");
}

TEST(Pdo, PacksAndUnpacksMappedObjectsLittleEndian) {
  PdoMapping tpdo;
  tpdo.cob_id = 0x187;
  tpdo.entry_count = 3;
  tpdo.entries = {PdoObject::kStatusword, PdoObject::kPositionActual, PdoObject::kTorqueActual};
  EXPECT_EQ(tpdo.ByteLength(), 8);
  DriveProcessData in;
  in.statusword = 0x1637;
  in.position_actual = -123456;
  in.torque_actual = -500;
  const CanFrame f = PackPdo(tpdo, in);
  EXPECT_EQ(f, MakeFrame(0x187, {0x37, 0x16, 0xC0, 0x1D, 0xFE, 0xFF, 0x0C, 0xFE}));
  DriveProcessData out;
  ASSERT_TRUE(UnpackPdo(tpdo, f, out));
  EXPECT_EQ(out.statusword, 0x1637);
  EXPECT_EQ(out.position_actual, -123456);
  EXPECT_EQ(out.torque_actual, -500);
}

TEST(Pdo, WrongIdOrLengthLeavesDataUntouched) {
  PdoMapping rpdo;
  rpdo.cob_id = 0x201;
  rpdo.entry_count = 2;
  rpdo.entries = {PdoObject::kControlword, PdoObject::kTargetPosition};
  DriveProcessData d;
  d.target_position = 77;
  EXPECT_FALSE(UnpackPdo(rpdo, MakeFrame(0x201, {0x0F, 0, 1, 2}), d));
  EXPECT_FALSE(UnpackPdo(rpdo, MakeFrame(0x202, {0x0F, 0, 1, 2, 3, 4}), d));
  EXPECT_EQ(d.target_position, 77);
}

TEST(Pdo, ObjectsAreFoundByTheirYamlNames) {
  const auto o = FindPdoObject("target_position");
  ASSERT_TRUE(o.has_value());
  EXPECT_EQ(GetPdoObjectInfo(*o).index, 0x607A);
  EXPECT_EQ(GetPdoObjectInfo(*o).bits, 32);
  EXPECT_FALSE(FindPdoObject("target_velocity").has_value());
}

}  // namespace
}  // namespace foresight::drivers
