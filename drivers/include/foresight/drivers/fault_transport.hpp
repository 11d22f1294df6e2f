// A fault-injecting wrapper around any CanTransport, for hardware-in-the-loop and simulator runs.
// On the controller's side it injects what a peer cannot cause (bus-off, a full TX queue); on the
// simulator's side it injects wire faults (loss, delay, reordering, corrupted frames) on the
// frames sent through it. Faults act inside time windows on the owner's clock (virtual or wall),
// which the owner passes in once per cycle with SetNow. Frames received through the wrapper pass
// unchanged; only bus-off adds frames to the receive side (its error frames).
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>
#include <string>
#include <vector>

#include "foresight/drivers/can_transport.hpp"

namespace foresight::drivers {

// Active when start_ns <= now < start_ns + duration_ns; a negative duration means forever.
struct FaultWindow {
  std::int64_t start_ns = 0;
  std::int64_t duration_ns = -1;

  bool Contains(std::int64_t now_ns) const;
  bool operator==(const FaultWindow& other) const = default;
};

enum class CanFaultKind { kLoss, kDelay, kReorder, kCorrupt, kBusOff, kTxFull };
inline constexpr std::size_t kCanFaultKindCount = 6;

// "can_loss", "can_delay", "can_reorder", "can_corrupt", "bus_off", "tx_full".
const char* CanFaultName(CanFaultKind kind);

struct CanFault {
  CanFaultKind kind = CanFaultKind::kLoss;
  FaultWindow window;
  double rate = 0.0;          // kLoss, kReorder, kCorrupt: probability per frame, in [0, 1]
  std::int64_t delay_ns = 0;  // kDelay: extra latency per frame, > 0

  bool operator==(const CanFault& other) const = default;
};

// Parses KIND@START_S[+DURATION_S][:PARAM] (command line), e.g. "can_loss@2+3:0.01" (1 % loss
// from 2 s for 3 s), "can_delay@2+1:6ms" (unit ns, us, ms or s), "bus_off@5+0.5", "tx_full@5+0.2".
// Times are seconds after the run's start, which is `origin_ns` on the owner's clock; without a
// duration the fault lasts to the end of the run. PARAM is the rate for can_loss, can_reorder and
// can_corrupt (required), the delay for can_delay (required), absent for bus_off and tx_full.
// Configure time. Throws std::invalid_argument naming the text, the field and what is expected.
CanFault ParseCanFault(const std::string& text, std::int64_t origin_ns);
// The canonical text of a fault, which ParseCanFault reads back to the same fault.
std::string FormatCanFault(const CanFault& fault, std::int64_t origin_ns);

// What the wrapper did, per fault. Monotonic.
struct FaultCounters {
  std::uint64_t lost = 0;             // sent frames not forwarded (Send said kSent)
  std::uint64_t delayed = 0;          // frames held by an active can_delay
  std::uint64_t reordered = 0;        // frames held and forwarded after the next frame
  std::uint64_t corrupted = 0;        // frames with one data bit flipped
  std::uint64_t refused_bus_off = 0;  // Sends answered kBusOff
  std::uint64_t refused_tx_full = 0;  // Sends answered kQueueFull (the tx_full backlog was full)
  std::uint64_t delay_overflow = 0;   // frames the full delay line could not hold (also in `lost`)
};

// Wraps `inner`, which must outlive the wrapper. Configure time: the constructor allocates every
// buffer and throws std::invalid_argument for a fault with a rate outside [0, 1] or a can_delay
// without a positive delay. Run time: SetNow, Send, Receive and Flush never allocate, lock, log or
// throw. Not thread-safe: one thread at a time, like every CanTransport.
//
// Outgoing frames pass, in order: bus-off (refused: kBusOff) -> tx_full backlog -> loss -> corrupt
// -> reorder -> delay line -> inner.Send. Frames the wrapper keeps (backlog, reorder hold, delay
// line) are forwarded in the order they were sent. Overlapping windows of one kind combine: the
// highest rate and the longest delay apply. No fault is active before the first SetNow.
// - can_loss: with probability `rate` a frame is not forwarded, and Send still says kSent.
// - can_corrupt: with probability `rate` one data bit is flipped (frames with dlc 0 are left alone).
// - can_reorder: with probability `rate` a frame is held and forwarded right after the next frame
//   (or on the first Flush once no reorder window is active).
// - can_delay: frames are held until now >= sent + delay_ns, then forwarded on SetNow, Send or
//   Flush; Send says kSent. Frames sent after the window still queue behind the held ones.
// - bus_off: on entering the window Receive yields a bus-off error frame and on leaving it a
//   restart frame (MakeBusStateErrorFrame); Send says kBusOff and forwards nothing in between.
// - tx_full: Send keeps frames in a backlog of kBacklogCapacity (kQueued), then refuses them
//   (kQueueFull). After the window the backlog drains in order on Flush and Send; a frame the inner
//   transport refuses (kQueueFull, kBusOff) stays at the front and is retried on the next Flush.
// Random draws come from a splitmix64 stream seeded by `seed`, one draw per active rate fault per
// frame (two for a corrupted frame): the same seed and calls give the same faults.
class FaultTransport final : public CanTransport {
 public:
  static constexpr std::size_t kDelayCapacity = 256;   // frames in the delay line
  static constexpr std::size_t kBacklogCapacity = 64;  // frames in the tx_full backlog

  FaultTransport(CanTransport& inner, std::vector<CanFault> faults, std::uint64_t seed);
  FaultTransport(const FaultTransport&) = delete;
  FaultTransport& operator=(const FaultTransport&) = delete;

  // Sets the owner's time (ns, never backwards: an earlier time is ignored) once per cycle, before
  // Send and Receive: updates which faults are active, raises bus-off error frames and forwards
  // delayed frames that are due.
  void SetNow(std::int64_t now_ns);

  SendStatus Send(const CanFrame& frame) override;
  // The wrapper's bus-off error frames first, then the inner transport's frames.
  ReceiveStatus Receive(CanFrame& frame) override;
  // Forwards what is due (reorder hold, tx_full backlog, delay line), then flushes the inner one.
  void Flush() override;
  // The inner transport's stats with the wrapper's changes merged in: tx_queued, tx_rejected,
  // error_frames, bus_off_events, restarts and rx_dropped add the wrapper's own counts (its
  // backlog, its refusals, its error frames, counted by ApplyErrorFrame when they are raised in
  // SetNow); state is kBusOff while the wrapper's bus-off is in force, else the inner state.
  const TransportStats& stats() const override;

  const FaultCounters& counters() const { return counters_; }
  // Whether a fault of this kind is active at the time of the last SetNow.
  bool active(CanFaultKind kind) const { return active_[Index(kind)]; }
  // When a fault of this kind first acted on a frame (bus_off: first entered), -1 if never.
  std::int64_t first_injected_ns(CanFaultKind kind) const { return first_injected_ns_[Index(kind)]; }
  std::int64_t now_ns() const { return now_ns_; }

 private:
  struct Delayed {
    CanFrame frame;
    std::int64_t release_ns = 0;
  };
  static std::size_t Index(CanFaultKind kind) { return static_cast<std::size_t>(kind); }

  void UpdateActive();
  void RaiseBusState(bool bus_off);
  void MarkInjected(CanFaultKind kind);
  double NextUniform();
  SendStatus PassWire(const CanFrame& frame);
  SendStatus Emit(const CanFrame& frame);
  void ReleaseDue();
  void ReleaseHeld();
  void DrainBacklog();

  CanTransport& inner_;
  std::vector<CanFault> faults_;
  std::uint64_t rng_state_;
  std::int64_t now_ns_;

  // Per kind, for the current time: active, the combined rate, the combined delay.
  std::array<bool, kCanFaultKindCount> active_{};
  std::array<double, kCanFaultKindCount> rate_{};
  std::int64_t delay_ns_ = 0;
  std::array<std::int64_t, kCanFaultKindCount> first_injected_ns_{};
  bool bus_off_ = false;

  FrameQueue backlog_;               // tx_full
  FrameQueue error_rx_;              // bus-off error frames waiting for Receive
  std::vector<Delayed> delay_line_;  // ring, capacity kDelayCapacity
  std::size_t delay_head_ = 0;
  std::size_t delay_size_ = 0;
  CanFrame held_;  // reorder
  bool has_held_ = false;

  FaultCounters counters_;
  TransportStats own_;  // the wrapper's own counts, merged by stats()
  mutable TransportStats merged_;
};

}  // namespace foresight::drivers
