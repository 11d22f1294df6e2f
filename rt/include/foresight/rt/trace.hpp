// The controller's trace: each thread records fixed-size events into its own TraceRing
// (wait-free, allocation-free after construction); a non-real-time TraceWriter drains the rings
// and writes Chrome trace-event JSON, which Perfetto (ui.perfetto.dev) and chrome://tracing open.
#pragma once

#include <atomic>
#include <cstddef>
#include <cstdint>
#include <ctime>
#include <filesystem>
#include <memory>
#include <mutex>
#include <string>
#include <vector>

namespace foresight::rt {

enum class TraceKind : std::uint8_t { kBegin, kEnd, kComplete, kInstant, kCounter };

// One event. `name` points to a string literal or other static storage: it is never copied and
// must outlive the TraceWriter that writes it. Times are CLOCK_MONOTONIC nanoseconds (or any one
// clock per trace); dur_ns only for kComplete; arg is kCounter's value, else an optional argument
// (written when not 0).
struct TraceRecord {
  TraceKind kind = TraceKind::kInstant;
  const char* name = "";
  std::int64_t ts_ns = 0;
  std::int64_t dur_ns = 0;
  std::int64_t arg = 0;
};

// CLOCK_MONOTONIC in nanoseconds (the vDSO: no system call, no allocation).
inline std::int64_t TraceNowNs() {
  timespec t{};
  clock_gettime(CLOCK_MONOTONIC, &t);
  return static_cast<std::int64_t>(t.tv_sec) * 1'000'000'000 + t.tv_nsec;
}
// The calling thread's kernel thread id (gettid), for TraceWriter::Register.
std::int64_t CurrentThreadId();

// A bounded ring of records from its one writer (the thread that owns it) to its one reader (the
// drainer). Both sides are wait-free. A record pushed into a full ring is dropped and counted;
// unread records are never overwritten and the writer never waits.
class TraceRing {
 public:
  // Allocates room for `capacity` records, rounded up to a power of two (configure time).
  // Throws std::invalid_argument when capacity is 0 or above 2^30.
  explicit TraceRing(std::size_t capacity);
  TraceRing(const TraceRing&) = delete;
  TraceRing& operator=(const TraceRing&) = delete;

  // Writer: real-time safe. False (and counted in dropped()) when the ring is full.
  bool Push(const TraceRecord& record) {
    const std::uint64_t head = head_.load(std::memory_order_relaxed);
    if (head - tail_cache_ == capacity_) {
      tail_cache_ = tail_.load(std::memory_order_acquire);
      if (head - tail_cache_ == capacity_) {
        dropped_.store(dropped_.load(std::memory_order_relaxed) + 1, std::memory_order_relaxed);
        return false;
      }
    }
    slots_[head & mask_] = record;
    head_.store(head + 1, std::memory_order_release);
    return true;
  }
  // Writer shorthands, stamped with TraceNowNs().
  bool Begin(const char* name, std::int64_t arg = 0) { return Push({TraceKind::kBegin, name, TraceNowNs(), 0, arg}); }
  bool End(const char* name) { return Push({TraceKind::kEnd, name, TraceNowNs(), 0, 0}); }
  bool Complete(const char* name, std::int64_t start_ns, std::int64_t dur_ns, std::int64_t arg = 0) {
    return Push({TraceKind::kComplete, name, start_ns, dur_ns, arg});
  }
  bool Instant(const char* name, std::int64_t arg = 0) {
    return Push({TraceKind::kInstant, name, TraceNowNs(), 0, arg});
  }
  bool Counter(const char* name, std::int64_t value) {
    return Push({TraceKind::kCounter, name, TraceNowNs(), 0, value});
  }

  // Reader: wait-free. False when empty.
  bool TryPop(TraceRecord* out) {
    const std::uint64_t tail = tail_.load(std::memory_order_relaxed);
    if (tail == head_.load(std::memory_order_acquire)) return false;
    *out = slots_[tail & mask_];
    tail_.store(tail + 1, std::memory_order_release);
    return true;
  }
  // Reader: appends every record available now to `out` (may allocate); returns how many.
  std::size_t DrainInto(std::vector<TraceRecord>& out);

  std::size_t capacity() const { return capacity_; }
  // Records refused because the ring was full (any thread).
  std::uint64_t dropped() const { return dropped_.load(std::memory_order_relaxed); }

 private:
  std::size_t capacity_, mask_;
  std::unique_ptr<TraceRecord[]> slots_;
  alignas(64) std::atomic<std::uint64_t> head_{0};  // written by the writer
  std::uint64_t tail_cache_ = 0;                    // the writer's last view of tail_
  std::atomic<std::uint64_t> dropped_{0};
  alignas(64) std::atomic<std::uint64_t> tail_{0};  // written by the reader
};

// Completes a kComplete record for the scope it lives in (start at construction, pushed at
// destruction). Real-time safe; the ring must outlive it.
class TraceScope {
 public:
  TraceScope(TraceRing& ring, const char* name, std::int64_t arg = 0)
      : ring_(ring), name_(name), arg_(arg), start_ns_(TraceNowNs()) {}
  ~TraceScope() { ring_.Complete(name_, start_ns_, TraceNowNs() - start_ns_, arg_); }
  TraceScope(const TraceScope&) = delete;
  TraceScope& operator=(const TraceScope&) = delete;

 private:
  TraceRing& ring_;
  const char* name_;
  std::int64_t arg_, start_ns_;
};

// Collects the rings' records and writes them as one trace. Not real-time: it allocates, locks a
// mutex (never one a ring's writer takes) and throws. Register and Unregister may be called from
// any thread; Drain and WriteChromeJson from one drainer thread at a time.
class TraceWriter {
 public:
  TraceWriter();
  ~TraceWriter();
  TraceWriter(const TraceWriter&) = delete;
  TraceWriter& operator=(const TraceWriter&) = delete;

  // Adds a ring under a thread name and id (CurrentThreadId() on the ring's writer thread). The
  // ring must outlive this writer, or be unregistered first. Throws std::invalid_argument when it
  // is registered already.
  void Register(TraceRing& ring, std::string thread_name, std::int64_t tid);
  // Drains the ring one last time and forgets it (its records stay). Throws
  // std::invalid_argument when it is not registered.
  void Unregister(TraceRing& ring);

  // Moves every record now in the rings into memory; returns how many.
  std::size_t Drain();
  // Records held so far, and those the rings dropped (registered and unregistered ones).
  std::size_t event_count() const;
  std::uint64_t dropped() const;

  // Drains, then writes {"traceEvents":[...],"displayTimeUnit":"ns","otherData":{...}}, streamed:
  // per thread a thread_name metadata event ("M"), then its events ordered by time (stable):
  // "B"/"E", "X" (dur clamped to >= 0), "i" (thread scope), "C" (args.value); ts and dur in
  // microseconds with the nanoseconds kept exactly; pid 1, tid as registered. A "B" left open at
  // the end gets an "E" at its thread's last timestamp (the latest ts, or end of an "X"), so every
  // begin has its end; an "E" with no open "B" on its thread (its "B" was dropped) is left out.
  // otherData holds "dropped_records". Throws std::runtime_error naming the file when it cannot
  // be written.
  void WriteChromeJson(const std::filesystem::path& path);

 private:
  struct Thread;
  mutable std::mutex mutex_;
  std::vector<std::unique_ptr<Thread>> threads_;
};

}  // namespace foresight::rt
