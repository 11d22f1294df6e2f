// Expedited SDO client for one node (CiA 301): one transfer at a time, with a timeout and the
// server's abort codes. Pure: it builds the frames to send and consumes the responses; the caller
// owns the transport. Allocation-free; one thread.
#pragma once

#include "foresight/drivers/canopen_codec.hpp"

#include <cstdint>

namespace foresight::drivers {

enum class SdoStatus : std::uint8_t {
  kIdle,     // nothing started
  kPending,  // waiting for the server
  kDone,     // confirmed; value() holds the uploaded value
  kAborted,  // the server aborted: abort_code() says why
  kTimeout,  // no answer within the timeout (abort code 0x05040000 sent to the server)
};

const char* SdoStatusName(SdoStatus status);

class SdoClient {
 public:
  SdoClient(std::uint8_t node_id, std::int64_t timeout_ns) : node_id_(node_id), timeout_ns_(timeout_ns) {}

  // Start a write of `size_bytes` (1..4) / a read; returns the request frame to send. Starting
  // while a transfer is pending abandons it.
  CanFrame StartDownload(std::uint16_t index, std::uint8_t subindex, std::uint32_t value, std::uint8_t size_bytes,
                         std::int64_t now_ns);
  CanFrame StartUpload(std::uint16_t index, std::uint8_t subindex, std::int64_t now_ns);

  // Feeds a frame from the bus; returns true when it was this client's response (matched by
  // node, index and subindex). Mismatched responses are ignored.
  bool OnFrame(const CanFrame& frame);
  // Checks the timeout; when it expires, returns true and fills `abort_out` with the abort to
  // send to the server.
  bool CheckTimeout(std::int64_t now_ns, CanFrame& abort_out);

  SdoStatus status() const { return status_; }
  std::uint32_t value() const { return value_; }
  std::uint32_t abort_code() const { return abort_code_; }

 private:
  std::uint8_t node_id_;
  std::int64_t timeout_ns_;
  SdoStatus status_ = SdoStatus::kIdle;
  bool upload_ = false;
  std::uint16_t index_ = 0;
  std::uint8_t subindex_ = 0;
  std::uint32_t value_ = 0;
  std::uint32_t abort_code_ = 0;
  std::int64_t deadline_ns_ = 0;
};

}  // namespace foresight::drivers
