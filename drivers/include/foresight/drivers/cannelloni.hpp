// The cannelloni UDP wire format (version 2), pure encode/decode: a 5-byte header (version,
// opcode, sequence number, big-endian 16-bit frame count), then per frame a big-endian 4-byte
// can_id with the Linux flag bits (EFF 0x80000000, RTR 0x40000000, ERR 0x20000000), a length
// byte (top bit set: CAN FD, followed by a flags byte) and the data bytes. Classical frames
// only are produced; CAN FD frames in received packets are skipped and counted.
#pragma once

#include "foresight/drivers/can_frame.hpp"

#include <cstddef>
#include <cstdint>
#include <span>

namespace foresight::drivers {

inline constexpr std::uint8_t kCannelloniVersion = 2;
inline constexpr std::uint8_t kCannelloniOpData = 0;
inline constexpr std::size_t kCannelloniHeaderBytes = 5;
inline constexpr std::size_t kCannelloniMaxFrameBytes = 4 + 1 + 8;

// Bytes needed for a packet of these frames.
std::size_t CannelloniPacketSize(std::span<const CanFrame> frames);

// Writes one DATA packet; returns its size, or 0 when `out` is too small or more than 65535 frames.
std::size_t EncodeCannelloni(std::span<const CanFrame> frames, std::uint8_t sequence, std::span<std::uint8_t> out);

enum class CannelloniError : std::uint8_t {
  kNone,
  kTooShort,  // shorter than the header
  kBadVersion,
  kBadOpcode,      // not DATA (ACK/NACK are not used by the tool over UDP)
  kTruncated,      // the count promised more frames than the packet holds
  kBadLength,      // a classical frame longer than 8 bytes
  kTooManyFrames,  // more frames than `frames` can hold
};

const char* CannelloniErrorName(CannelloniError error);

struct CannelloniPacket {
  std::uint8_t sequence = 0;
  std::size_t frame_count = 0;  // classical frames written to the output span
  std::size_t fd_skipped = 0;   // CAN FD frames skipped
  CannelloniError error = CannelloniError::kNone;
};

// Decodes one packet into `frames` (frames decoded before an error are kept).
CannelloniPacket DecodeCannelloni(std::span<const std::uint8_t> packet, std::span<CanFrame> frames);

}  // namespace foresight::drivers
