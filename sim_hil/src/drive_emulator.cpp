#include "foresight/sim_hil/drive_emulator.hpp"

#include <algorithm>
#include <cmath>

namespace foresight::sim_hil {
namespace {

using drivers::CanFrame;
using drivers::Cia402State;
using drivers::FrameQueue;
using drivers::NmtState;

// Object dictionary entries the server knows (CiA 301 / CiA 402).
constexpr std::uint32_t kDeviceTypeServo402 = 0x00020192;
constexpr std::uint16_t kEmcyFollowingError = 0x8611;
constexpr std::uint16_t kEmcyHeartbeat = 0x8130;  // life guard or heartbeat error
constexpr double kTargetWindowMm = 0.5;
constexpr std::int16_t kMovingTorquePermille = 50;

struct ObjectInfo {
  std::uint16_t index;
  std::uint8_t size;
  bool writable;
};

constexpr ObjectInfo kObjects[] = {
    {0x1000, 4, false}, {0x1001, 1, false}, {0x1016, 4, true},  {0x1017, 2, true},  {0x6040, 2, true},
    {0x6041, 2, false}, {0x6060, 1, true},  {0x6061, 1, false}, {0x6064, 4, false}, {0x6065, 4, true},
    {0x6072, 2, true},  {0x607A, 4, true},  {0x6081, 4, true},
};

const ObjectInfo* FindObject(std::uint16_t index) {
  for (const ObjectInfo& o : kObjects) {
    if (o.index == index) return &o;
  }
  return nullptr;
}

}  // namespace

DriveEmulator::DriveEmulator(const drivers::NodeConfig& node, const DriveEmulatorOptions& options)
    : node_(node), options_(options), object_width_mm_(options.gripper_object_width_mm) {
  const bool gripper = node_.role == drivers::NodeRole::kGripper;
  position_counts_ =
      gripper ? options.initial_opening_mm * node_.gripper.counts_per_mm
              : options.initial_joint_rad[static_cast<std::size_t>(node_.axis.joint)] * node_.axis.counts_per_rad;
  target_counts_ = position_counts_;
  heartbeat_ms_ = static_cast<std::uint16_t>(node_.heartbeat_period_ms);
  following_window_counts_ = static_cast<std::uint32_t>(0.1 * CountsPerUnit());
  profile_velocity_counts_s_ = static_cast<std::uint32_t>(50.0 * CountsPerUnit());
}

double DriveEmulator::CountsPerUnit() const {
  return node_.role == drivers::NodeRole::kGripper ? node_.gripper.counts_per_mm : node_.axis.counts_per_rad;
}

double DriveEmulator::position() const { return position_counts_ / CountsPerUnit(); }
double DriveEmulator::target() const { return target_counts_ / CountsPerUnit(); }

std::uint16_t DriveEmulator::Statusword() const {
  std::uint16_t extra = drivers::statusword::kRemote;
  const bool enabled = state_ == Cia402State::kOperationEnabled;
  if (node_.role == drivers::NodeRole::kGripper) {
    if (set_point_ack_) extra |= drivers::statusword::kSetPointAcknowledge;
    if (enabled && std::abs(position_counts_ - target_counts_) < kTargetWindowMm * CountsPerUnit()) {
      extra |= drivers::statusword::kTargetReached;
    }
  } else if (enabled) {
    extra |= drivers::statusword::kSetPointAcknowledge;  // CSP: following the target
  }
  return drivers::EncodeStatusword(state_, extra);
}

void DriveEmulator::EnterFault(std::uint16_t code) {
  if (state_ == Cia402State::kFault || state_ == Cia402State::kFaultReactionActive) return;
  state_ = Cia402State::kFaultReactionActive;
  velocity_counts_s_ = 0.0;
  error_register_ = 0x01;
  pending_emcy_ = code;
  emcy_due_ = true;
}

void DriveEmulator::InjectFault(std::uint16_t emcy_code) { EnterFault(emcy_code); }

void DriveEmulator::Reset(FrameQueue& out) {
  // Power-on values, then the boot-up message; the node waits in pre-operational.
  nmt_ = NmtState::kPreOperational;
  state_ = Cia402State::kNotReadyToSwitchOn;
  consumer_ms_ = 0;
  consumer_seen_ = false;
  mode_ = 0;
  heartbeat_ms_ = static_cast<std::uint16_t>(node_.heartbeat_period_ms);
  controlword_ = previous_controlword_ = 0;
  rx_ = drivers::DriveProcessData{};
  target_counts_ = position_counts_;
  set_point_ack_ = false;
  booted_ = true;
  out.Push(drivers::EncodeHeartbeat(node_.node_id, NmtState::kBootUp));
}

void DriveEmulator::OnFrame(const CanFrame& frame, std::int64_t now_ns, FrameQueue& out) {
  if (silent_ || !booted_ || frame.error) return;
  // NMT: for this node or for all.
  if (const auto nmt = drivers::DecodeNmt(frame)) {
    if (nmt->node_id != 0 && nmt->node_id != node_.node_id) return;
    switch (nmt->command) {
      case drivers::NmtCommand::kStart:
        nmt_ = NmtState::kOperational;
        break;
      case drivers::NmtCommand::kStop:
        nmt_ = NmtState::kStopped;
        break;
      case drivers::NmtCommand::kEnterPreOperational:
        nmt_ = NmtState::kPreOperational;
        break;
      case drivers::NmtCommand::kResetNode:
      case drivers::NmtCommand::kResetCommunication:
        Reset(out);
        break;
    }
    next_heartbeat_ns_ = now_ns;
    return;
  }
  // The controller's heartbeat, consumed in every NMT state.
  if (consumer_ms_ > 0 && frame.id == drivers::kHeartbeatBase + consumer_node_id_ && frame.dlc == 1) {
    consumer_seen_ = true;
    consumer_heard_ns_ = now_ns;
    return;
  }
  if (nmt_ == NmtState::kStopped) return;
  if (frame.id == drivers::kSdoRxBase + node_.node_id) return HandleSdo(frame, out);
  if (nmt_ != NmtState::kOperational) return;
  // SYNC: apply the RPDO received since the last one, then answer with the TPDOs.
  if (frame.id == drivers::kSyncCobId && frame.dlc <= 1) return OnSync(out);
  for (const drivers::PdoMapping& pdo : node_.rpdos) {
    if (drivers::UnpackPdo(pdo, frame, rx_)) return;
  }
}

void DriveEmulator::HandleSdo(const CanFrame& frame, FrameQueue& out) {
  if (sdo_muted_) return;
  const auto request = drivers::DecodeSdoRequest(frame);
  if (!request || request->kind == drivers::SdoKind::kAbort) return;
  const std::uint32_t reply_id = drivers::kSdoTxBase + node_.node_id;
  auto abort = [&](std::uint32_t code) {
    out.Push(drivers::EncodeSdoAbort(reply_id, request->index, request->subindex, code));
  };
  if (request->kind == drivers::SdoKind::kUnsupported) return abort(drivers::kSdoAbortCommandInvalid);
  const ObjectInfo* object = FindObject(request->index);
  if (object == nullptr) return abort(drivers::kSdoAbortNoObject);
  // 1016h (consumer heartbeat time) has one entry, sub-index 1; everything else sub-index 0.
  if (request->subindex != (object->index == 0x1016 ? 1 : 0)) return abort(drivers::kSdoAbortNoSubindex);
  // Reads.
  if (request->kind == drivers::SdoKind::kUpload) {
    std::uint32_t value = 0;
    switch (object->index) {
      case 0x1000:
        value = kDeviceTypeServo402;
        break;
      case 0x1001:
        value = error_register_;
        break;
      case 0x1016:
        value = (static_cast<std::uint32_t>(consumer_node_id_) << 16) | consumer_ms_;
        break;
      case 0x1017:
        value = heartbeat_ms_;
        break;
      case 0x6040:
        value = controlword_;
        break;
      case 0x6041:
        value = Statusword();
        break;
      case 0x6060:
      case 0x6061:
        value = static_cast<std::uint8_t>(mode_);
        break;
      case 0x6064:
        value = static_cast<std::uint32_t>(
            static_cast<std::int32_t>(std::lround(position_counts_ + encoder_offset_counts_)));
        break;
      case 0x6065:
        value = following_window_counts_;
        break;
      case 0x6072:
        value = max_torque_permille_;
        break;
      case 0x607A:
        value = static_cast<std::uint32_t>(static_cast<std::int32_t>(std::lround(target_counts_)));
        break;
      case 0x6081:
        value = profile_velocity_counts_s_;
        break;
      default:
        break;
    }
    out.Push(drivers::EncodeSdoUploadResponse(node_.node_id, request->index, request->subindex, value, object->size));
    return;
  }
  // Writes: access, size, then value checks.
  if (!object->writable) return abort(drivers::kSdoAbortReadOnly);
  if (request->size_bytes != object->size) return abort(drivers::kSdoAbortLengthMismatch);
  const std::uint32_t v = request->value;
  switch (object->index) {
    case 0x1016:
      consumer_node_id_ = static_cast<std::uint8_t>((v >> 16) & 0x7F);
      consumer_ms_ = static_cast<std::uint16_t>(v & 0xFFFF);
      consumer_seen_ = false;  // monitoring starts with the first heartbeat heard
      break;
    case 0x1017:
      heartbeat_ms_ = static_cast<std::uint16_t>(v);
      break;
    case 0x6040:
      controlword_ = static_cast<std::uint16_t>(v);
      break;
    case 0x6060: {
      const auto mode = static_cast<std::int8_t>(v);
      const bool ok = node_.role == drivers::NodeRole::kGripper ? mode == drivers::kModeProfilePosition
                                                                : mode == drivers::kModeCyclicSynchronousPosition;
      if (!ok) return abort(drivers::kSdoAbortValueRange);
      mode_ = mode;
      break;
    }
    case 0x6065:
      following_window_counts_ = v;
      break;
    case 0x6072:
      max_torque_permille_ = static_cast<std::uint16_t>(v);
      break;
    case 0x607A:
      target_counts_ = static_cast<std::int32_t>(v);
      break;
    case 0x6081:
      profile_velocity_counts_s_ = v;
      break;
    default:
      break;
  }
  out.Push(drivers::EncodeSdoDownloadResponse(node_.node_id, request->index, request->subindex));
}

void DriveEmulator::OnSync(FrameQueue& out) {
  // The CiA 402 state machine takes the controlword in effect from this SYNC on.
  previous_controlword_ = controlword_;
  controlword_ = rx_.controlword;
  const Cia402State before = state_;
  state_ = drivers::NextDeviceState(state_, controlword_, previous_controlword_);
  if (before == Cia402State::kFault && state_ != Cia402State::kFault) {
    // Fault reset: clear the error and say so.
    error_register_ = 0;
    pending_emcy_ = 0;
    emcy_due_ = true;
  }
  const bool enabled = state_ == Cia402State::kOperationEnabled;
  if (node_.role == drivers::NodeRole::kGripper) {
    // Profile position: a rising new-set-point bit latches target and force limit.
    const bool new_set_point = (controlword_ & drivers::controlword::kNewSetPoint) != 0;
    if (enabled && new_set_point && !set_point_ack_) {
      target_counts_ = rx_.target_position;
      max_torque_permille_ = rx_.max_torque;
      blocked_ = false;
      set_point_ack_ = true;
    } else if (!new_set_point) {
      set_point_ack_ = false;
    }
    if (!enabled) target_counts_ = position_counts_;
  } else {
    // CSP: the target in effect is the one received before this SYNC; disabled drives hold.
    target_counts_ = enabled ? static_cast<double>(rx_.target_position) : position_counts_;
    if (enabled && std::abs(target_counts_ - position_counts_) > following_window_counts_) {
      EnterFault(kEmcyFollowingError);
    }
  }
  // TPDOs with the state after this SYNC.
  drivers::DriveProcessData tx;
  tx.statusword = Statusword();
  tx.modes_of_operation_display = mode_;
  tx.position_actual = static_cast<std::int32_t>(std::lround(position_counts_ + encoder_offset_counts_));
  tx.velocity_actual = static_cast<std::int32_t>(std::lround(velocity_counts_s_));
  tx.torque_actual = node_.role == drivers::NodeRole::kGripper
                         ? (blocked_ ? static_cast<std::int16_t>(max_torque_permille_)
                                     : (std::abs(velocity_counts_s_) > 0.0 ? kMovingTorquePermille : std::int16_t{0}))
                         : std::int16_t{0};
  for (const drivers::PdoMapping& pdo : node_.tpdos) out.Push(drivers::PackPdo(pdo, tx));
}

void DriveEmulator::WatchController(std::int64_t now_ns) {
  // Heartbeat consumer (1016h): the controller silent past the consumer time -> quick stop (the
  // abort connection option 6007h = 3), once per silence, with an EMCY saying why.
  if (consumer_ms_ == 0 || !consumer_seen_ ||
      now_ns - consumer_heard_ns_ <= static_cast<std::int64_t>(consumer_ms_) * 1'000'000) {
    return;
  }
  consumer_seen_ = false;
  if (state_ == Cia402State::kOperationEnabled) {
    state_ = Cia402State::kQuickStopActive;
    target_counts_ = position_counts_;
    velocity_counts_s_ = 0.0;
  }
  error_register_ |= 0x10;  // communication error
  pending_emcy_ = kEmcyHeartbeat;
  emcy_due_ = true;
}

void DriveEmulator::Advance(std::int64_t now_ns, FrameQueue& out) {
  if (!booted_) {
    // Power-up: the boot-up message now, the first heartbeat one period later.
    last_advance_ns_ = now_ns;
    next_heartbeat_ns_ = now_ns + static_cast<std::int64_t>(node_.heartbeat_period_ms) * 1'000'000;
    if (!silent_) Reset(out);
    return;
  }
  const double dt_s = std::max(0.0, static_cast<double>(now_ns - last_advance_ns_) * 1e-9);
  last_advance_ns_ = now_ns;
  if (state_ == Cia402State::kNotReadyToSwitchOn) state_ = Cia402State::kSwitchOnDisabled;  // self test done
  if (state_ == Cia402State::kFaultReactionActive) state_ = Cia402State::kFault;            // brake applied
  // Dynamics: only an enabled drive moves.
  const bool enabled = state_ == Cia402State::kOperationEnabled;
  const double previous = position_counts_;
  if (enabled && node_.role == drivers::NodeRole::kGripper) {
    // Constant profile velocity towards the target; an object stops closing fingers.
    const double step = static_cast<double>(profile_velocity_counts_s_) * dt_s;
    double next = position_counts_ + std::clamp(target_counts_ - position_counts_, -step, step);
    const double object_counts = object_width_mm_ * CountsPerUnit();
    if (object_width_mm_ >= 0.0 && next < object_counts && target_counts_ < object_counts && max_torque_permille_ > 0) {
      next = std::max(next, object_counts);
      blocked_ = next <= object_counts;
    }
    if (stalled_) {
      next = position_counts_;
      blocked_ = std::abs(target_counts_ - position_counts_) > 0.5 * CountsPerUnit();
    }
    position_counts_ = next;
  } else if (enabled) {
    // First-order lag with the drive's own velocity limit.
    const double vmax = options_.velocity_limit_scale * node_.axis.max_velocity_rad_s * CountsPerUnit();
    const double alpha = 1.0 - std::exp(-dt_s / options_.time_constant_s);
    const double step = std::clamp((target_counts_ - position_counts_) * alpha, -vmax * dt_s, vmax * dt_s);
    position_counts_ += step;
    if (std::abs(target_counts_ - position_counts_) > following_window_counts_) EnterFault(kEmcyFollowingError);
  }
  velocity_counts_s_ = dt_s > 0.0 ? (position_counts_ - previous) / dt_s : 0.0;
  WatchController(now_ns);
  if (silent_) return;
  // EMCY (fault or reset) and heartbeat when due.
  if (emcy_due_) {
    drivers::Emergency emcy;
    emcy.error_code = pending_emcy_;
    emcy.error_register = error_register_;
    out.Push(drivers::EncodeEmergency(node_.node_id, emcy));
    emcy_due_ = false;
  }
  if (heartbeat_ms_ > 0 && !heartbeat_muted_ && now_ns >= next_heartbeat_ns_) {
    out.Push(drivers::EncodeHeartbeat(node_.node_id, nmt_));
    next_heartbeat_ns_ = now_ns + static_cast<std::int64_t>(heartbeat_ms_) * 1'000'000;
  }
}

DriveEmulatorSet::DriveEmulatorSet(const drivers::DeviceConfig& config, drivers::CanTransport& transport,
                                   const DriveEmulatorOptions& options)
    : transport_(transport), out_(512) {
  for (const drivers::NodeConfig& node : config.nodes)
    drives_.push_back(std::make_unique<DriveEmulator>(node, options));
}

void DriveEmulatorSet::Step(std::int64_t now_ns) {
  CanFrame frame;
  while (transport_.Receive(frame) == drivers::ReceiveStatus::kFrame) {
    for (auto& d : drives_) d->OnFrame(frame, now_ns, out_);
  }
  for (auto& d : drives_) d->Advance(now_ns, out_);
  while (out_.Pop(frame)) {
    transport_.Send(frame);
    ++frames_sent_;
  }
  transport_.Flush();
}

}  // namespace foresight::sim_hil
