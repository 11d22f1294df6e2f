// CiA 402 drive profile: statusword decoding, controlword commands, the device's state machine
// (pure, used by the drive emulators) and the master's side of it (Cia402Drive), which walks a
// drive to Operation Enabled, out of it, and through fault reset. Pure and allocation-free.
#pragma once

#include <cstdint>

namespace foresight::drivers {

enum class Cia402State : std::uint8_t {
  kNotReadyToSwitchOn,
  kSwitchOnDisabled,
  kReadyToSwitchOn,
  kSwitchedOn,
  kOperationEnabled,
  kQuickStopActive,
  kFaultReactionActive,
  kFault,
};

const char* Cia402StateName(Cia402State state);

// Statusword bits beyond the state bits.
namespace statusword {
inline constexpr std::uint16_t kVoltageEnabled = 1u << 4;
inline constexpr std::uint16_t kWarning = 1u << 7;
inline constexpr std::uint16_t kRemote = 1u << 9;
inline constexpr std::uint16_t kTargetReached = 1u << 10;
inline constexpr std::uint16_t kSetPointAcknowledge = 1u << 12;  // profile position; CSP: following the target
inline constexpr std::uint16_t kFollowingError = 1u << 13;
}  // namespace statusword

// Controlword values (CiA 402 table "device control commands") and profile position bits.
namespace controlword {
inline constexpr std::uint16_t kDisableVoltage = 0x0000;
inline constexpr std::uint16_t kQuickStop = 0x0002;
inline constexpr std::uint16_t kShutdown = 0x0006;
inline constexpr std::uint16_t kSwitchOn = 0x0007;  // also "disable operation"
inline constexpr std::uint16_t kEnableOperation = 0x000F;
inline constexpr std::uint16_t kFaultReset = 0x0080;    // acts on the rising edge
inline constexpr std::uint16_t kNewSetPoint = 1u << 4;  // absolute target, taken after the current one
}  // namespace controlword

// Modes of operation (0x6060).
inline constexpr std::int8_t kModeProfilePosition = 1;
inline constexpr std::int8_t kModeCyclicSynchronousPosition = 8;

// State from a statusword, by the CiA 402 bit patterns (bits 0-3, 5, 6).
Cia402State DecodeStatusword(std::uint16_t statusword);
// The state bits of a statusword (voltage-enabled set where the drive is powered); `extra` ORed in.
std::uint16_t EncodeStatusword(Cia402State state, std::uint16_t extra = 0);

// The device side: the next state after receiving `controlword` (the previous one is needed for
// the fault-reset edge). Faults enter through kFaultReactionActive, which the device leaves on
// its own (pass `fault_reaction_done`). Transition numbers follow CiA 402 (T2..T16).
Cia402State NextDeviceState(Cia402State state, std::uint16_t controlword, std::uint16_t previous_controlword,
                            bool fault_reaction_done = true);

// The master's side of one drive. Per cycle: Update(statusword) gives the controlword to send.
// While the drive is not in Operation Enabled, the caller must send the actual position as the
// target (hold_target() says so): the enable step then cannot make the drive jump.
class Cia402Drive {
 public:
  // kQuickStop: an enabled drive goes to Quick Stop Active (it stops and holds, powered) and
  // stays there; any other state goes to Switch On Disabled. Back to kEnabled walks it up again.
  enum class Goal : std::uint8_t { kDisabled, kEnabled, kQuickStop };

  void SetGoal(Goal goal) { goal_ = goal; }
  // Asks for one fault reset (a rising edge of bit 7); ignored unless the drive is in Fault.
  void RequestFaultReset() { reset_requested_ = true; }

  // Takes the drive's state from a statusword without choosing a command.
  void Observe(std::uint16_t statusword);
  // Controlword for this cycle, given the statusword just received.
  std::uint16_t Update(std::uint16_t statusword);

  Cia402State state() const { return state_; }
  bool enabled() const { return state_ == Cia402State::kOperationEnabled; }
  bool faulted() const { return state_ == Cia402State::kFault || state_ == Cia402State::kFaultReactionActive; }
  // True while the target must track the actual position (every state but Operation Enabled).
  bool hold_target() const { return !enabled(); }

 private:
  Cia402State state_ = Cia402State::kNotReadyToSwitchOn;
  Goal goal_ = Goal::kDisabled;
  bool reset_requested_ = false;
  bool reset_edge_high_ = false;
};

}  // namespace foresight::drivers
