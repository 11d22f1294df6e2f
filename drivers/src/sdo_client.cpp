#include "foresight/drivers/sdo_client.hpp"

namespace foresight::drivers {

const char* SdoStatusName(SdoStatus status) {
  switch (status) {
    case SdoStatus::kIdle:
      return "idle";
    case SdoStatus::kPending:
      return "pending";
    case SdoStatus::kDone:
      return "done";
    case SdoStatus::kAborted:
      return "aborted";
    case SdoStatus::kTimeout:
      return "timeout";
  }
  return "unknown";
}

CanFrame SdoClient::StartDownload(std::uint16_t index, std::uint8_t subindex, std::uint32_t value,
                                  std::uint8_t size_bytes, std::int64_t now_ns) {
  status_ = SdoStatus::kPending;
  upload_ = false;
  index_ = index;
  subindex_ = subindex;
  value_ = value;
  abort_code_ = 0;
  deadline_ns_ = now_ns + timeout_ns_;
  return EncodeSdoDownloadRequest(node_id_, index, subindex, value, size_bytes);
}

CanFrame SdoClient::StartUpload(std::uint16_t index, std::uint8_t subindex, std::int64_t now_ns) {
  status_ = SdoStatus::kPending;
  upload_ = true;
  index_ = index;
  subindex_ = subindex;
  value_ = 0;
  abort_code_ = 0;
  deadline_ns_ = now_ns + timeout_ns_;
  return EncodeSdoUploadRequest(node_id_, index, subindex);
}

bool SdoClient::OnFrame(const CanFrame& frame) {
  if (status_ != SdoStatus::kPending) return false;
  const auto m = DecodeSdoResponse(frame);
  if (!m || m->node_id != node_id_ || m->index != index_ || m->subindex != subindex_) return false;
  // The confirmation must match the kind of transfer in flight; anything else ends it.
  if (m->kind == SdoKind::kAbort) {
    status_ = SdoStatus::kAborted;
    abort_code_ = m->value;
  } else if (m->kind == SdoKind::kDownload && !upload_) {
    status_ = SdoStatus::kDone;
  } else if (m->kind == SdoKind::kUpload && upload_) {
    status_ = SdoStatus::kDone;
    value_ = m->value;
  } else {
    status_ = SdoStatus::kAborted;
    abort_code_ = kSdoAbortCommandInvalid;
  }
  return true;
}

bool SdoClient::CheckTimeout(std::int64_t now_ns, CanFrame& abort_out) {
  if (status_ != SdoStatus::kPending || now_ns < deadline_ns_) return false;
  status_ = SdoStatus::kTimeout;
  abort_code_ = kSdoAbortTimeout;
  abort_out = EncodeSdoAbort(kSdoRxBase + node_id_, index_, subindex_, kSdoAbortTimeout);
  return true;
}

}  // namespace foresight::drivers
