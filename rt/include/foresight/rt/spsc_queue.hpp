// A bounded queue from one producer thread to one consumer thread for commands and events:
// moodycamel's ReaderWriterQueue (Debian's libreaderwriterqueue-dev), used only through its
// non-allocating calls, so that neither side ever allocates, locks or blocks after construction.
// A push into a full queue is refused and counted, never waited on.
#pragma once

// It synchronises through standalone fences, which GCC's ThreadSanitizer does not model: the
// TSan preset suppresses the false reports inside it (tests/tsan.supp).
#include <readerwriterqueue/readerwriterqueue.h>

#include <atomic>
#include <cstddef>
#include <cstdint>

namespace foresight::rt {

template <class T>
class SpscQueue {
 public:
  // Allocates room for `capacity` elements (configure time).
  explicit SpscQueue(std::size_t capacity) : queue_(capacity), capacity_(capacity) {}
  SpscQueue(const SpscQueue&) = delete;
  SpscQueue& operator=(const SpscQueue&) = delete;

  // Producer: false (and counted in dropped()) when the queue is full.
  bool TryPush(const T& value) {
    if (queue_.try_enqueue(value)) return true;
    dropped_.fetch_add(1, std::memory_order_relaxed);
    return false;
  }
  // Consumer: false when empty.
  bool TryPop(T* out) { return queue_.try_dequeue(*out); }

  std::size_t capacity() const { return capacity_; }
  std::size_t size_approx() const { return queue_.size_approx(); }
  std::uint64_t dropped() const { return dropped_.load(std::memory_order_relaxed); }

 private:
  moodycamel::ReaderWriterQueue<T> queue_;
  std::size_t capacity_;
  std::atomic<std::uint64_t> dropped_{0};
};

}  // namespace foresight::rt
