// CANopen drive emulators: the simulated twins of the arm's CiA 402 axes and the gripper, built
// from the same device configuration, usable on every CanTransport (virtual bus, SocketCAN,
// CAN over UDP). Each implements NMT, an expedited SDO server over its object dictionary,
// heartbeat production, a heartbeat consumer of the controller (1016h; silence -> quick stop), SYNC-triggered TPDOs,
// RPDO targets applied at SYNC, the CiA 402 device state machine, EMCY on faults (injected, or a following error),
// first-order joint dynamics with a velocity limit and a following-error limit (CSP axes), and a profile-position
// gripper that stops on an object at its force limit.
//
// Uses foresight::drivers for codecs only. Construction allocates; OnFrame/Advance/Step do not.
// One thread.
#pragma once

#include "foresight/drivers/can_transport.hpp"
#include "foresight/drivers/canopen_codec.hpp"
#include "foresight/drivers/cia402.hpp"
#include "foresight/drivers/device_config.hpp"

#include <array>
#include <cstdint>
#include <memory>
#include <vector>

namespace foresight::sim_hil {

struct DriveEmulatorOptions {
  double time_constant_s = 0.02;              // CSP position loop, first order
  double velocity_limit_scale = 1.25;         // drive limit = scale x configured max velocity
  std::array<double, 6> initial_joint_rad{};  // axis positions at power-up, by joint
  double initial_opening_mm = 85.0;           // gripper opening at power-up
  double gripper_object_width_mm = -1.0;      // an object between the fingers; < 0: none
};

class DriveEmulator {
 public:
  DriveEmulator(const drivers::NodeConfig& node, const DriveEmulatorOptions& options);

  // One frame from the bus; replies (SDO, boot-up, TPDOs on SYNC) are appended to `out`.
  void OnFrame(const drivers::CanFrame& frame, std::int64_t now_ns, drivers::FrameQueue& out);
  // Dynamics up to now; heartbeats and EMCY that are due are appended to `out`.
  void Advance(std::int64_t now_ns, drivers::FrameQueue& out);

  // Faults for tests: a drive fault with this EMCY code; a dead node (sends and hears nothing);
  // a dead heartbeat producer (PDOs go on); an SDO server that stops answering; an object
  // between the gripper fingers.
  void InjectFault(std::uint16_t emcy_code);
  void SetSilent(bool silent) { silent_ = silent; }
  void SetHeartbeatMuted(bool muted) { heartbeat_muted_ = muted; }
  void SetSdoMuted(bool muted) { sdo_muted_ = muted; }
  void SetObjectWidth(double width_mm) { object_width_mm_ = width_mm; }
  // An encoder that jumps: the reported position moves by `delta` (rad or mm) at once, the
  // mechanics do not.
  void JumpEncoder(double delta) { encoder_offset_counts_ += delta * CountsPerUnit(); }
  // A gripper that stalls: it stops where it is, at its force limit, whatever its target.
  void SetStalled(bool stalled) { stalled_ = stalled; }

  drivers::Cia402State state() const { return state_; }
  drivers::NmtState nmt_state() const { return nmt_; }
  double position() const;  // rad (axes) or mm (gripper)
  double target() const;    // the target in use, same units

 private:
  void HandleSdo(const drivers::CanFrame& frame, drivers::FrameQueue& out);
  void OnSync(drivers::FrameQueue& out);
  void Reset(drivers::FrameQueue& out);
  void EnterFault(std::uint16_t code);
  void WatchController(std::int64_t now_ns);
  std::uint16_t Statusword() const;
  double CountsPerUnit() const;

  drivers::NodeConfig node_;
  DriveEmulatorOptions options_;
  drivers::NmtState nmt_ = drivers::NmtState::kBootUp;
  drivers::Cia402State state_ = drivers::Cia402State::kNotReadyToSwitchOn;
  drivers::DriveProcessData rx_;   // latest RPDO contents (applied at SYNC)
  std::uint16_t controlword_ = 0;  // in effect
  std::uint16_t previous_controlword_ = 0;
  std::int8_t mode_ = 0;
  std::uint16_t heartbeat_ms_ = 0;
  std::uint32_t following_window_counts_ = 0;
  std::uint32_t profile_velocity_counts_s_ = 0;
  std::uint16_t max_torque_permille_ = 0;
  double position_counts_ = 0.0;
  double velocity_counts_s_ = 0.0;
  double target_counts_ = 0.0;
  double object_width_mm_ = -1.0;
  double encoder_offset_counts_ = 0.0;  // added to what the TPDOs report
  bool stalled_ = false;
  bool set_point_ack_ = false;
  bool blocked_ = false;
  bool booted_ = false;
  bool silent_ = false;
  bool sdo_muted_ = false;
  bool heartbeat_muted_ = false;
  std::uint16_t pending_emcy_ = 0;
  bool emcy_due_ = false;
  std::uint8_t error_register_ = 0;
  std::int64_t last_advance_ns_ = 0;
  std::uint8_t consumer_node_id_ = 0;  // 1016h sub 1: whose heartbeat, and how long a silence may be
  std::uint16_t consumer_ms_ = 0;
  bool consumer_seen_ = false;
  std::int64_t consumer_heard_ns_ = 0;
  std::int64_t next_heartbeat_ns_ = 0;
};

// All the slaves of a configuration on one transport.
class DriveEmulatorSet {
 public:
  // `transport` must outlive the set.
  DriveEmulatorSet(const drivers::DeviceConfig& config, drivers::CanTransport& transport,
                   const DriveEmulatorOptions& options = {});
  // Receives everything pending, lets each drive react, advances them, sends their frames.
  void Step(std::int64_t now_ns);
  DriveEmulator& drive(int node) { return *drives_[static_cast<std::size_t>(node)]; }
  int size() const { return static_cast<int>(drives_.size()); }
  std::uint64_t frames_sent() const { return frames_sent_; }

 private:
  drivers::CanTransport& transport_;
  std::vector<std::unique_ptr<DriveEmulator>> drives_;
  drivers::FrameQueue out_;
  std::uint64_t frames_sent_ = 0;
};

}  // namespace foresight::sim_hil
