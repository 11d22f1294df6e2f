#include "foresight/drivers/can_transport.hpp"

#include <linux/can/error.h>
#include <time.h>

namespace foresight::drivers {

const char* BusStateName(BusState state) {
  switch (state) {
    case BusState::kErrorActive:
      return "error-active";
    case BusState::kErrorWarning:
      return "error-warning";
    case BusState::kErrorPassive:
      return "error-passive";
    case BusState::kBusOff:
      return "bus-off";
  }
  return "unknown";
}

void ApplyErrorFrame(const CanFrame& error_frame, TransportStats& stats) {
  ++stats.error_frames;
  const std::uint32_t cls = error_frame.id;
  // Error counters ride in data[6..7] of every error frame that carries them.
  if ((cls & CAN_ERR_CNT) != 0 || (cls & CAN_ERR_CRTL) != 0) {
    stats.tx_error_counter = error_frame.data[6];
    stats.rx_error_counter = error_frame.data[7];
  }
  // Controller state changes: warning and passive levels, back to active.
  if ((cls & CAN_ERR_CRTL) != 0) {
    const std::uint8_t crtl = error_frame.data[1];
    if ((crtl & (CAN_ERR_CRTL_RX_PASSIVE | CAN_ERR_CRTL_TX_PASSIVE)) != 0) {
      stats.state = BusState::kErrorPassive;
    } else if ((crtl & (CAN_ERR_CRTL_RX_WARNING | CAN_ERR_CRTL_TX_WARNING)) != 0) {
      stats.state = BusState::kErrorWarning;
    } else if ((crtl & CAN_ERR_CRTL_ACTIVE) != 0) {
      stats.state = BusState::kErrorActive;
    }
    if ((crtl & CAN_ERR_CRTL_RX_OVERFLOW) != 0) ++stats.rx_dropped;
  }
  // Bus-off wins over everything else in the same frame; a restart ends it.
  if ((cls & CAN_ERR_BUSOFF) != 0) {
    if (stats.state != BusState::kBusOff) ++stats.bus_off_events;
    stats.state = BusState::kBusOff;
  } else if ((cls & CAN_ERR_RESTARTED) != 0) {
    ++stats.restarts;
    stats.state = BusState::kErrorActive;
  }
}

void CountReceived(const CanFrame& frame, TransportStats& stats) {
  if (frame.error) {
    ApplyErrorFrame(frame, stats);
  } else {
    ++stats.rx_frames;
  }
}

std::int64_t MonotonicNowNs() {
  timespec ts{};
  clock_gettime(CLOCK_MONOTONIC, &ts);
  return static_cast<std::int64_t>(ts.tv_sec) * 1'000'000'000 + ts.tv_nsec;
}

CanFrame MakeBusStateErrorFrame(BusState state, bool restarted) {
  CanFrame frame;
  frame.error = true;
  frame.dlc = 8;
  switch (state) {
    case BusState::kBusOff:
      frame.id = CAN_ERR_BUSOFF;
      break;
    case BusState::kErrorPassive:
      frame.id = CAN_ERR_CRTL;
      frame.data[1] = CAN_ERR_CRTL_TX_PASSIVE;
      break;
    case BusState::kErrorWarning:
      frame.id = CAN_ERR_CRTL;
      frame.data[1] = CAN_ERR_CRTL_TX_WARNING;
      break;
    case BusState::kErrorActive:
      frame.id = CAN_ERR_CRTL;
      frame.data[1] = CAN_ERR_CRTL_ACTIVE;
      break;
  }
  if (restarted) frame.id |= CAN_ERR_RESTARTED;
  return frame;
}

}  // namespace foresight::drivers
