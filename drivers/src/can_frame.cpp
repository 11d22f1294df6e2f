#include "foresight/drivers/can_frame.hpp"

#include <cassert>

namespace foresight::drivers {

bool CanFrame::operator==(const CanFrame& other) const {
  return id == other.id && extended == other.extended && remote == other.remote && error == other.error &&
         dlc == other.dlc && data == other.data;
}

CanFrame MakeFrame(std::uint32_t id, std::initializer_list<std::uint8_t> bytes) {
  assert(bytes.size() <= 8);
  CanFrame frame;
  frame.id = id;
  frame.extended = id > kMaxStandardId;
  frame.dlc = static_cast<std::uint8_t>(bytes.size());
  std::size_t i = 0;
  for (std::uint8_t b : bytes) frame.data[i++] = b;
  return frame;
}

FrameQueue::FrameQueue(std::size_t capacity) : slots_(capacity) {}

bool FrameQueue::Push(const CanFrame& frame) {
  if (full()) return false;
  slots_[(head_ + size_) % slots_.size()] = frame;
  ++size_;
  return true;
}

bool FrameQueue::Pop(CanFrame& frame) {
  if (empty()) return false;
  frame = slots_[head_];
  head_ = (head_ + 1) % slots_.size();
  --size_;
  return true;
}

const CanFrame& FrameQueue::Front() const {
  assert(!empty());
  return slots_[head_];
}

}  // namespace foresight::drivers
