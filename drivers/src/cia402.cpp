#include "foresight/drivers/cia402.hpp"

namespace foresight::drivers {
namespace {

bool Is(std::uint16_t cw, std::uint16_t mask, std::uint16_t value) { return (cw & mask) == value; }

}  // namespace

const char* Cia402StateName(Cia402State state) {
  switch (state) {
    case Cia402State::kNotReadyToSwitchOn:
      return "not ready to switch on";
    case Cia402State::kSwitchOnDisabled:
      return "switch on disabled";
    case Cia402State::kReadyToSwitchOn:
      return "ready to switch on";
    case Cia402State::kSwitchedOn:
      return "switched on";
    case Cia402State::kOperationEnabled:
      return "operation enabled";
    case Cia402State::kQuickStopActive:
      return "quick stop active";
    case Cia402State::kFaultReactionActive:
      return "fault reaction active";
    case Cia402State::kFault:
      return "fault";
  }
  return "unknown";
}

Cia402State DecodeStatusword(std::uint16_t sw) {
  // Patterns over bits 0-3 and 6 (mask 0x4F), with bit 5 too where it matters (mask 0x6F).
  if ((sw & 0x4F) == 0x00) return Cia402State::kNotReadyToSwitchOn;
  if ((sw & 0x4F) == 0x40) return Cia402State::kSwitchOnDisabled;
  if ((sw & 0x6F) == 0x21) return Cia402State::kReadyToSwitchOn;
  if ((sw & 0x6F) == 0x23) return Cia402State::kSwitchedOn;
  if ((sw & 0x6F) == 0x27) return Cia402State::kOperationEnabled;
  if ((sw & 0x6F) == 0x07) return Cia402State::kQuickStopActive;
  if ((sw & 0x4F) == 0x0F) return Cia402State::kFaultReactionActive;
  if ((sw & 0x4F) == 0x08) return Cia402State::kFault;
  // Any other pattern is not a valid state: treat as not ready (the safe reading).
  return Cia402State::kNotReadyToSwitchOn;
}

std::uint16_t EncodeStatusword(Cia402State state, std::uint16_t extra) {
  std::uint16_t sw = 0;
  switch (state) {
    case Cia402State::kNotReadyToSwitchOn:
      sw = 0x0000;
      break;
    case Cia402State::kSwitchOnDisabled:
      sw = 0x0040;
      break;
    case Cia402State::kReadyToSwitchOn:
      sw = 0x0021;
      break;
    case Cia402State::kSwitchedOn:
      sw = 0x0023 | statusword::kVoltageEnabled;
      break;
    case Cia402State::kOperationEnabled:
      sw = 0x0027 | statusword::kVoltageEnabled;
      break;
    case Cia402State::kQuickStopActive:
      sw = 0x0007 | statusword::kVoltageEnabled;
      break;
    case Cia402State::kFaultReactionActive:
      sw = 0x000F | statusword::kVoltageEnabled;
      break;
    case Cia402State::kFault:
      sw = 0x0008;
      break;
  }
  return static_cast<std::uint16_t>(sw | extra);
}

Cia402State NextDeviceState(Cia402State state, std::uint16_t cw, std::uint16_t previous_cw, bool fault_reaction_done) {
  const bool shutdown = Is(cw, 0x87, 0x06);
  const bool switch_on = Is(cw, 0x8F, 0x07);
  const bool enable_operation = Is(cw, 0x8F, 0x0F);
  const bool disable_voltage = Is(cw, 0x82, 0x00);
  const bool quick_stop = Is(cw, 0x86, 0x02);
  const bool reset_edge = (cw & 0x80) != 0 && (previous_cw & 0x80) == 0;
  switch (state) {
    case Cia402State::kNotReadyToSwitchOn:
      return Cia402State::kSwitchOnDisabled;  // T1
    case Cia402State::kSwitchOnDisabled:
      return shutdown ? Cia402State::kReadyToSwitchOn : state;  // T2
    case Cia402State::kReadyToSwitchOn:
      if (switch_on || enable_operation) return Cia402State::kSwitchedOn;        // T3
      if (disable_voltage || quick_stop) return Cia402State::kSwitchOnDisabled;  // T7
      return state;
    case Cia402State::kSwitchedOn:
      if (enable_operation) return Cia402State::kOperationEnabled;               // T4
      if (shutdown) return Cia402State::kReadyToSwitchOn;                        // T6
      if (disable_voltage || quick_stop) return Cia402State::kSwitchOnDisabled;  // T10
      return state;
    case Cia402State::kOperationEnabled:
      if (switch_on) return Cia402State::kSwitchedOn;              // T5
      if (shutdown) return Cia402State::kReadyToSwitchOn;          // T8
      if (disable_voltage) return Cia402State::kSwitchOnDisabled;  // T9
      if (quick_stop) return Cia402State::kQuickStopActive;        // T11
      return state;
    case Cia402State::kQuickStopActive:
      if (disable_voltage) return Cia402State::kSwitchOnDisabled;   // T12
      if (enable_operation) return Cia402State::kOperationEnabled;  // T16
      return state;
    case Cia402State::kFaultReactionActive:
      return fault_reaction_done ? Cia402State::kFault : state;  // T14
    case Cia402State::kFault:
      return reset_edge ? Cia402State::kSwitchOnDisabled : state;  // T15
  }
  return state;
}

void Cia402Drive::Observe(std::uint16_t sw) { state_ = DecodeStatusword(sw); }

std::uint16_t Cia402Drive::Update(std::uint16_t sw) {
  Observe(sw);
  // Fault: no power; on request, bit 7 low for one cycle then high (the rising edge).
  if (state_ == Cia402State::kFault) {
    if (!reset_requested_) return controlword::kDisableVoltage;
    reset_edge_high_ = !reset_edge_high_;
    return reset_edge_high_ ? controlword::kFaultReset : controlword::kDisableVoltage;
  }
  reset_requested_ = false;
  reset_edge_high_ = false;
  if (state_ == Cia402State::kFaultReactionActive || state_ == Cia402State::kNotReadyToSwitchOn) {
    return controlword::kDisableVoltage;
  }
  if (goal_ == Goal::kQuickStop) return controlword::kQuickStop;
  // Walk towards the goal one transition per cycle.
  if (goal_ == Goal::kEnabled) {
    switch (state_) {
      case Cia402State::kSwitchOnDisabled:
        return controlword::kShutdown;
      case Cia402State::kReadyToSwitchOn:
        return controlword::kSwitchOn;
      case Cia402State::kSwitchedOn:
      case Cia402State::kOperationEnabled:
        return controlword::kEnableOperation;
      default:  // quick stop active, fault states: leave them through switch on disabled
        return controlword::kDisableVoltage;
    }
  }
  switch (state_) {
    case Cia402State::kOperationEnabled:
      return controlword::kSwitchOn;  // disable operation
    case Cia402State::kQuickStopActive:
      return controlword::kDisableVoltage;
    default:
      return controlword::kShutdown;  // rest in Ready to Switch On
  }
}

}  // namespace foresight::drivers
