#include "foresight/drivers/cannelloni.hpp"

namespace foresight::drivers {
namespace {

constexpr std::uint32_t kEffFlag = 0x80000000u;
constexpr std::uint32_t kRtrFlag = 0x40000000u;
constexpr std::uint32_t kErrFlag = 0x20000000u;
constexpr std::uint8_t kFdLengthBit = 0x80;

std::size_t FrameBytes(const CanFrame& f) { return 5 + (f.remote ? 0 : f.dlc); }

}  // namespace

const char* CannelloniErrorName(CannelloniError error) {
  switch (error) {
    case CannelloniError::kNone:
      return "no error";
    case CannelloniError::kTooShort:
      return "packet shorter than the 5-byte header";
    case CannelloniError::kBadVersion:
      return "unsupported version (expected 2)";
    case CannelloniError::kBadOpcode:
      return "unsupported opcode (expected DATA)";
    case CannelloniError::kTruncated:
      return "packet ends inside a frame";
    case CannelloniError::kBadLength:
      return "classical frame longer than 8 bytes";
    case CannelloniError::kTooManyFrames:
      return "more frames than the receive buffer holds";
  }
  return "unknown";
}

std::size_t CannelloniPacketSize(std::span<const CanFrame> frames) {
  std::size_t size = kCannelloniHeaderBytes;
  for (const CanFrame& f : frames) size += FrameBytes(f);
  return size;
}

std::size_t EncodeCannelloni(std::span<const CanFrame> frames, std::uint8_t sequence, std::span<std::uint8_t> out) {
  const std::size_t size = CannelloniPacketSize(frames);
  if (size > out.size() || frames.size() > 0xFFFF) return 0;
  out[0] = kCannelloniVersion;
  out[1] = kCannelloniOpData;
  out[2] = sequence;
  out[3] = static_cast<std::uint8_t>(frames.size() >> 8);
  out[4] = static_cast<std::uint8_t>(frames.size() & 0xFF);
  std::size_t at = kCannelloniHeaderBytes;
  for (const CanFrame& f : frames) {
    // can_id with the Linux flag bits, big-endian; then the length and the data.
    std::uint32_t id = f.id;
    if (f.extended) id |= kEffFlag;
    if (f.remote) id |= kRtrFlag;
    if (f.error) id |= kErrFlag;
    for (int b = 3; b >= 0; --b) out[at++] = static_cast<std::uint8_t>(id >> (8 * b));
    out[at++] = f.dlc;
    if (!f.remote) {
      for (std::size_t i = 0; i < f.dlc; ++i) out[at++] = f.data[i];
    }
  }
  return size;
}

CannelloniPacket DecodeCannelloni(std::span<const std::uint8_t> packet, std::span<CanFrame> frames) {
  CannelloniPacket result;
  if (packet.size() < kCannelloniHeaderBytes) {
    result.error = CannelloniError::kTooShort;
    return result;
  }
  result.sequence = packet[2];
  if (packet[0] != kCannelloniVersion) {
    result.error = CannelloniError::kBadVersion;
    return result;
  }
  if (packet[1] != kCannelloniOpData) {
    result.error = CannelloniError::kBadOpcode;
    return result;
  }
  const std::size_t count = static_cast<std::size_t>(packet[3]) << 8 | packet[4];
  std::size_t at = kCannelloniHeaderBytes;
  for (std::size_t n = 0; n < count; ++n) {
    if (at + 5 > packet.size()) {
      result.error = CannelloniError::kTruncated;
      return result;
    }
    std::uint32_t id = 0;
    for (int b = 0; b < 4; ++b) id = id << 8 | packet[at++];
    const std::uint8_t length_byte = packet[at++];
    const bool fd = (length_byte & kFdLengthBit) != 0;
    const std::size_t length = fd ? (length_byte & 0x7F) : length_byte;
    if (fd) ++at;  // the CAN FD flags byte
    const bool remote = !fd && (id & kRtrFlag) != 0;
    const std::size_t data_bytes = remote ? 0 : length;
    if (at + data_bytes > packet.size()) {
      result.error = CannelloniError::kTruncated;
      return result;
    }
    if (fd) {
      ++result.fd_skipped;
      at += data_bytes;
      continue;
    }
    if (length > 8) {
      result.error = CannelloniError::kBadLength;
      return result;
    }
    if (result.frame_count == frames.size()) {
      result.error = CannelloniError::kTooManyFrames;
      return result;
    }
    CanFrame& f = frames[result.frame_count++];
    f = CanFrame{};
    f.error = (id & kErrFlag) != 0;
    f.extended = (id & kEffFlag) != 0;
    f.remote = remote;
    f.id = id & (f.extended || f.error ? kMaxExtendedId : kMaxStandardId);
    f.dlc = static_cast<std::uint8_t>(length);
    for (std::size_t i = 0; i < data_bytes; ++i) f.data[i] = packet[at++];
  }
  return result;
}

}  // namespace foresight::drivers
