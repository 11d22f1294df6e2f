#include "foresight/drivers/sdo_client.hpp"

#include <gtest/gtest.h>

namespace foresight::drivers {
namespace {

constexpr std::int64_t kTimeoutNs = 100'000'000;

TEST(SdoClient, DownloadIsConfirmed) {
  SdoClient c(5, kTimeoutNs);
  const CanFrame request = c.StartDownload(0x1017, 0, 100, 2, 0);
  EXPECT_EQ(request.id, 0x605u);
  EXPECT_EQ(c.status(), SdoStatus::kPending);
  EXPECT_TRUE(c.OnFrame(EncodeSdoDownloadResponse(5, 0x1017, 0)));
  EXPECT_EQ(c.status(), SdoStatus::kDone);
}

TEST(SdoClient, UploadReturnsTheValue) {
  SdoClient c(5, kTimeoutNs);
  c.StartUpload(0x1000, 0, 0);
  EXPECT_TRUE(c.OnFrame(EncodeSdoUploadResponse(5, 0x1000, 0, 0x00020192, 4)));
  EXPECT_EQ(c.status(), SdoStatus::kDone);
  EXPECT_EQ(c.value(), 0x00020192u);
}

TEST(SdoClient, AbortCodeIsReported) {
  SdoClient c(5, kTimeoutNs);
  c.StartDownload(0x6041, 0, 1, 2, 0);
  EXPECT_TRUE(c.OnFrame(EncodeSdoAbort(0x585, 0x6041, 0, kSdoAbortReadOnly)));
  EXPECT_EQ(c.status(), SdoStatus::kAborted);
  EXPECT_EQ(c.abort_code(), 0x06010002u);
  EXPECT_STREQ(SdoAbortText(c.abort_code()), "attempt to write a read only object");
}

TEST(SdoClient, ResponsesForOtherObjectsOrNodesAreIgnored) {
  SdoClient c(5, kTimeoutNs);
  c.StartDownload(0x1017, 0, 100, 2, 0);
  EXPECT_FALSE(c.OnFrame(EncodeSdoDownloadResponse(5, 0x6060, 0)));
  EXPECT_FALSE(c.OnFrame(EncodeSdoDownloadResponse(6, 0x1017, 0)));
  EXPECT_EQ(c.status(), SdoStatus::kPending);
  // An upload answer to a download is a protocol error.
  EXPECT_TRUE(c.OnFrame(EncodeSdoUploadResponse(5, 0x1017, 0, 1, 2)));
  EXPECT_EQ(c.status(), SdoStatus::kAborted);
  EXPECT_EQ(c.abort_code(), kSdoAbortCommandInvalid);
}

TEST(SdoClient, TimesOutAtTheDeadlineAndAbortsTheServer) {
  SdoClient c(5, kTimeoutNs);
  c.StartUpload(0x6064, 0, 1'000);
  CanFrame abort;
  EXPECT_FALSE(c.CheckTimeout(1'000 + kTimeoutNs - 1, abort));
  EXPECT_TRUE(c.CheckTimeout(1'000 + kTimeoutNs, abort));
  EXPECT_EQ(c.status(), SdoStatus::kTimeout);
  EXPECT_EQ(abort, EncodeSdoAbort(0x605, 0x6064, 0, kSdoAbortTimeout));
  EXPECT_FALSE(c.OnFrame(EncodeSdoUploadResponse(5, 0x6064, 0, 1, 4)));  // too late
  EXPECT_STREQ(SdoStatusName(c.status()), "timeout");
}

}  // namespace
}  // namespace foresight::drivers
