// cannelloni UDP packets (drivers/cannelloni.hpp): any bytes decode to frames and an error code,
// never past the buffers; decoded frames are classical and in range, and encode back to a packet
// that decodes to the same frames.
#include "fuzz_support.hpp"
#include "fuzz_targets.hpp"

#include "foresight/drivers/cannelloni.hpp"

#include <array>
#include <vector>

namespace foresight::fuzz {
namespace {

constexpr std::size_t kFrameCapacity = 64;  // more than a UDP batch of ours carries

// Every decoded frame is a classical frame with an id its flags allow.
void CheckFrames(std::span<const drivers::CanFrame> frames) {
  for (const drivers::CanFrame& f : frames) {
    if (f.dlc > 8) Finding("cannelloni: decoded frame longer than 8 bytes");
    const std::uint32_t max_id = f.extended || f.error ? drivers::kMaxExtendedId : drivers::kMaxStandardId;
    if (f.id > max_id) Finding("cannelloni: decoded id outside its range");
  }
}

// Decoded frames encode into a packet that decodes to the same frames and sequence number.
void CheckRoundTrip(std::span<const drivers::CanFrame> frames, std::uint8_t sequence) {
  std::vector<std::uint8_t> packet(drivers::CannelloniPacketSize(frames));
  if (drivers::EncodeCannelloni(frames, sequence, packet) != packet.size()) Finding("cannelloni: encode failed");
  std::array<drivers::CanFrame, kFrameCapacity> again{};
  const drivers::CannelloniPacket p = drivers::DecodeCannelloni(packet, again);
  if (p.error != drivers::CannelloniError::kNone || p.sequence != sequence || p.frame_count != frames.size()) {
    Finding("cannelloni: an encoded packet does not decode");
  }
  for (std::size_t i = 0; i < frames.size(); ++i) {
    if (!(again[i] == frames[i])) Finding("cannelloni: Decode(Encode(frames)) differs from frames");
  }
}

}  // namespace

int FuzzCannelloni(const std::uint8_t* data, std::size_t size) {
  const std::span<const std::uint8_t> packet(data, size);
  std::array<drivers::CanFrame, kFrameCapacity> frames{};
  const drivers::CannelloniPacket p = drivers::DecodeCannelloni(packet, frames);
  (void)drivers::CannelloniErrorName(p.error);
  if (p.frame_count > frames.size()) Finding("cannelloni: more frames than the buffer holds");
  const std::span<const drivers::CanFrame> decoded(frames.data(), p.frame_count);
  CheckFrames(decoded);
  CheckRoundTrip(decoded, p.sequence);
  // A one-frame buffer: the same packet must stop cleanly at the buffer's end.
  std::array<drivers::CanFrame, 1> one{};
  const drivers::CannelloniPacket q = drivers::DecodeCannelloni(packet, one);
  if (q.frame_count > one.size()) Finding("cannelloni: more frames than the one-frame buffer holds");
  return 0;
}

}  // namespace foresight::fuzz
