// The one interface every CAN backend implements (SocketCAN, CAN over UDP, the virtual bus).
// All calls are non-blocking and allocation-free after construction, so the control cycle may
// call them; an instance is used by one thread at a time.
#pragma once

#include "foresight/drivers/can_frame.hpp"

#include <cstdint>

namespace foresight::drivers {

enum class SendStatus {
  kSent,       // handed to the bus (or the kernel)
  kQueued,     // the bus pushed back (ENOBUFS, TX queue full): kept in the backend's queue,
               // sent in order by a later Send or Flush
  kQueueFull,  // the backend's queue is full too: the frame was NOT sent (counted in tx_rejected)
  kBusOff,     // the controller is bus-off: the frame was NOT sent
  kError,      // any other failure (errno in last_errno): the frame was NOT sent
};

enum class ReceiveStatus {
  kFrame,  // `frame` holds a data, remote or error frame
  kEmpty,  // nothing pending
  kError,  // read failed (errno in last_errno)
};

// Controller state as reported by error frames (CiA 301 / ISO 11898 fault confinement).
enum class BusState { kErrorActive, kErrorWarning, kErrorPassive, kBusOff };

const char* BusStateName(BusState state);

// Counters surfaced by every backend. Monotonic over the transport's life.
struct TransportStats {
  std::uint64_t tx_frames = 0;     // frames handed to the bus
  std::uint64_t tx_queued = 0;     // frames that had to wait in the back-pressure queue
  std::uint64_t tx_rejected = 0;   // frames refused (queue full, bus-off)
  std::uint64_t rx_frames = 0;     // data/remote frames received
  std::uint64_t rx_dropped = 0;    // frames lost before we read them (SO_RXQ_OVFL, ring overflow, UDP gaps)
  std::uint64_t rx_malformed = 0;  // packets or frames that could not be decoded
  std::uint64_t error_frames = 0;  // error frames received
  std::uint64_t bus_off_events = 0;
  std::uint64_t restarts = 0;  // bus-off recoveries (CAN_ERR_RESTARTED)
  std::uint8_t tx_error_counter = 0;
  std::uint8_t rx_error_counter = 0;
  BusState state = BusState::kErrorActive;
  int last_errno = 0;
};

// Updates state and counters from one received error frame (SocketCAN error-class layout,
// linux/can/error.h). Pure; used by every backend so bus-off is reported the same way.
void ApplyErrorFrame(const CanFrame& error_frame, TransportStats& stats);

// Counts one received frame: error frames through ApplyErrorFrame, others as rx_frames.
void CountReceived(const CanFrame& frame, TransportStats& stats);

// CLOCK_MONOTONIC in nanoseconds: the receive timestamp of the real backends.
std::int64_t MonotonicNowNs();

// Builds the error frame a controller raises for a state change (bus-off, restart, passive);
// the virtual bus uses it to inject faults the way a kernel driver reports them.
CanFrame MakeBusStateErrorFrame(BusState state, bool restarted);

class CanTransport {
 public:
  virtual ~CanTransport() = default;

  // Sends one frame without waiting; see SendStatus for what happens under back-pressure.
  virtual SendStatus Send(const CanFrame& frame) = 0;
  // Takes one received frame if any, without waiting. Error frames update stats() first and are
  // then returned with frame.error set.
  virtual ReceiveStatus Receive(CanFrame& frame) = 0;
  // Pushes out what Send had to keep (queued frames, a UDP batch). Call once per cycle.
  virtual void Flush() = 0;
  virtual const TransportStats& stats() const = 0;
};

}  // namespace foresight::drivers
