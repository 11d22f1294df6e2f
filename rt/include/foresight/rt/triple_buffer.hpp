// A latest-value buffer from one writer thread to one reader thread (Orocos RTT's data-port
// idea): the writer fills its back slot and publishes it; the reader takes the newest published
// value when it wants one. Both sides are wait-free and allocation-free: three slots and one
// atomic byte. The reader never sees a torn value and skips values it was too slow for.
#pragma once

#include <array>
#include <atomic>
#include <cstdint>

namespace foresight::rt {

template <class T>
class TripleBuffer {
 public:
  explicit TripleBuffer(const T& initial = T{}) : slots_{initial, initial, initial} {}
  TripleBuffer(const TripleBuffer&) = delete;
  TripleBuffer& operator=(const TripleBuffer&) = delete;

  // Writer side. The slot to fill; it holds an older value (not necessarily the last written).
  T& Back() { return slots_[back_]; }
  // Makes Back() the newest value and hands the writer another slot.
  void Publish() {
    back_ = static_cast<std::uint8_t>(middle_.exchange(back_ | kFresh, std::memory_order_acq_rel) & kIndex);
  }
  void Write(const T& value) {
    Back() = value;
    Publish();
  }

  // Reader side. Takes the newest published value if one came since the last call; true then.
  bool Update() {
    if ((middle_.load(std::memory_order_relaxed) & kFresh) == 0) return false;
    front_ = static_cast<std::uint8_t>(middle_.exchange(front_, std::memory_order_acq_rel) & kIndex);
    return true;
  }
  // The reader's current value (the initial one until something was published and taken).
  const T& Front() const { return slots_[front_]; }
  const T& Read() {
    Update();
    return Front();
  }

 private:
  static constexpr std::uint8_t kIndex = 0x3, kFresh = 0x4;
  std::array<T, 3> slots_;
  std::uint8_t back_ = 0, front_ = 2;
  std::atomic<std::uint8_t> middle_{1};
};

}  // namespace foresight::rt
