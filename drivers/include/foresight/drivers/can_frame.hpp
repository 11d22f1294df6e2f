// Classical CAN frames and a fixed-capacity frame queue. Plain value types: nothing here
// allocates after construction, so they are safe on the control cycle.
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>
#include <vector>

namespace foresight::drivers {

inline constexpr std::uint32_t kMaxStandardId = 0x7FF;
inline constexpr std::uint32_t kMaxExtendedId = 0x1FFFFFFF;

// One classical CAN frame (no CAN FD). For an error frame (`error` true) `id` holds the
// SocketCAN error class bits (CAN_ERR_BUSOFF, ...) and `data` the error details.
struct CanFrame {
  std::uint32_t id = 0;  // 11-bit (base) or 29-bit (extended) identifier, no flag bits
  bool extended = false;
  bool remote = false;
  bool error = false;
  std::uint8_t dlc = 0;  // data length 0..8
  std::array<std::uint8_t, 8> data{};
  std::int64_t timestamp_ns = 0;  // CLOCK_MONOTONIC (or virtual) receive time; ignored on send

  bool operator==(const CanFrame& other) const;  // compares everything but the timestamp
};

// Builds a data frame from bytes (at most 8; more is a programming error).
CanFrame MakeFrame(std::uint32_t id, std::initializer_list<std::uint8_t> bytes);

// FIFO ring of frames whose capacity is fixed at construction (the only allocation).
// Push/Pop never allocate; not thread-safe.
class FrameQueue {
 public:
  explicit FrameQueue(std::size_t capacity);

  bool Push(const CanFrame& frame);  // false (frame not stored) when full
  bool Pop(CanFrame& frame);         // false when empty
  const CanFrame& Front() const;     // precondition: not empty

  std::size_t size() const { return size_; }
  std::size_t capacity() const { return slots_.size(); }
  bool empty() const { return size_ == 0; }
  bool full() const { return size_ == slots_.size(); }

 private:
  std::vector<CanFrame> slots_;
  std::size_t head_ = 0;
  std::size_t size_ = 0;
};

}  // namespace foresight::drivers
