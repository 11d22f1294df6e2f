#include "foresight/drivers/canopen_codec.hpp"

#include <algorithm>

namespace foresight::drivers {
namespace {

// The byte index `at + i` of a frame's data, as an index (the sum taken in size_t).
constexpr std::size_t At(int at, int i) { return static_cast<std::size_t>(at) + static_cast<std::size_t>(i); }

void PutU16(CanFrame& f, int at, std::uint16_t v) {
  f.data[At(at, 0)] = static_cast<std::uint8_t>(v & 0xFF);
  f.data[At(at, 1)] = static_cast<std::uint8_t>(v >> 8);
}

std::uint16_t GetU16(const CanFrame& f, int at) {
  return static_cast<std::uint16_t>(f.data[At(at, 0)] | (f.data[At(at, 1)] << 8));
}

void PutU32(CanFrame& f, int at, std::uint32_t v) {
  for (int i = 0; i < 4; ++i) f.data[At(at, i)] = static_cast<std::uint8_t>(v >> (8 * i));
}

std::uint32_t GetU32(const CanFrame& f, int at) {
  std::uint32_t v = 0;
  for (int i = 0; i < 4; ++i) v |= static_cast<std::uint32_t>(f.data[At(at, i)]) << (8 * i);
  return v;
}

CanFrame SdoFrame(std::uint32_t cob_id, std::uint8_t command, std::uint16_t index, std::uint8_t subindex,
                  std::uint32_t value) {
  CanFrame f;
  f.id = cob_id;
  f.dlc = 8;
  f.data[0] = command;
  PutU16(f, 1, index);
  f.data[3] = subindex;
  PutU32(f, 4, value);
  return f;
}

std::uint32_t MaskToSize(std::uint32_t value, std::uint8_t size_bytes) {
  return size_bytes >= 4 ? value : value & ((1u << (8 * size_bytes)) - 1u);
}

// Common part of request and response decoding: header fields and the abort case.
SdoMessage SdoHeader(const CanFrame& frame, std::uint32_t base) {
  SdoMessage m;
  m.node_id = static_cast<std::uint8_t>(frame.id - base);
  m.index = GetU16(frame, 1);
  m.subindex = frame.data[3];
  if ((frame.data[0] & 0xE0) == 0x80) {
    m.kind = SdoKind::kAbort;
    m.value = GetU32(frame, 4);
  }
  return m;
}

// Size of an expedited transfer from the command byte (n bits 3..2, s bit 0).
std::uint8_t ExpeditedSize(std::uint8_t command) {
  if ((command & 0x01) == 0) return 4;
  return static_cast<std::uint8_t>(4 - ((command >> 2) & 0x03));
}

bool IsPlainDataFrame(const CanFrame& frame) { return !frame.error && !frame.remote && !frame.extended; }

constexpr PdoObjectInfo kPdoObjects[] = {
    {"controlword", 0x6040, 0, 16, false},    {"modes_of_operation", 0x6060, 0, 8, true},
    {"target_position", 0x607A, 0, 32, true}, {"max_torque", 0x6072, 0, 16, false},
    {"statusword", 0x6041, 0, 16, false},     {"modes_of_operation_display", 0x6061, 0, 8, true},
    {"position_actual", 0x6064, 0, 32, true}, {"velocity_actual", 0x606C, 0, 32, true},
    {"torque_actual", 0x6077, 0, 16, true},
};

std::int64_t ReadObject(const DriveProcessData& d, PdoObject o) {
  switch (o) {
    case PdoObject::kControlword:
      return d.controlword;
    case PdoObject::kModesOfOperation:
      return d.modes_of_operation;
    case PdoObject::kTargetPosition:
      return d.target_position;
    case PdoObject::kMaxTorque:
      return d.max_torque;
    case PdoObject::kStatusword:
      return d.statusword;
    case PdoObject::kModesOfOperationDisplay:
      return d.modes_of_operation_display;
    case PdoObject::kPositionActual:
      return d.position_actual;
    case PdoObject::kVelocityActual:
      return d.velocity_actual;
    case PdoObject::kTorqueActual:
      return d.torque_actual;
  }
  return 0;
}

void WriteObject(DriveProcessData& d, PdoObject o, std::uint32_t raw) {
  switch (o) {
    case PdoObject::kControlword:
      d.controlword = static_cast<std::uint16_t>(raw);
      break;
    case PdoObject::kModesOfOperation:
      d.modes_of_operation = static_cast<std::int8_t>(raw);
      break;
    case PdoObject::kTargetPosition:
      d.target_position = static_cast<std::int32_t>(raw);
      break;
    case PdoObject::kMaxTorque:
      d.max_torque = static_cast<std::uint16_t>(raw);
      break;
    case PdoObject::kStatusword:
      d.statusword = static_cast<std::uint16_t>(raw);
      break;
    case PdoObject::kModesOfOperationDisplay:
      d.modes_of_operation_display = static_cast<std::int8_t>(raw);
      break;
    case PdoObject::kPositionActual:
      d.position_actual = static_cast<std::int32_t>(raw);
      break;
    case PdoObject::kVelocityActual:
      d.velocity_actual = static_cast<std::int32_t>(raw);
      break;
    case PdoObject::kTorqueActual:
      d.torque_actual = static_cast<std::int16_t>(raw);
      break;
  }
}

}  // namespace

const char* NmtStateName(NmtState state) {
  switch (state) {
    case NmtState::kBootUp:
      return "boot-up";
    case NmtState::kStopped:
      return "stopped";
    case NmtState::kOperational:
      return "operational";
    case NmtState::kPreOperational:
      return "pre-operational";
  }
  return "unknown";
}

CanFrame EncodeNmt(NmtCommand command, std::uint8_t node_id) {
  return MakeFrame(kNmtCobId, {static_cast<std::uint8_t>(command), node_id});
}

std::optional<NmtRequest> DecodeNmt(const CanFrame& frame) {
  if (!IsPlainDataFrame(frame) || frame.id != kNmtCobId || frame.dlc != 2) return std::nullopt;
  const auto command = static_cast<NmtCommand>(frame.data[0]);
  switch (command) {
    case NmtCommand::kStart:
    case NmtCommand::kStop:
    case NmtCommand::kEnterPreOperational:
    case NmtCommand::kResetNode:
    case NmtCommand::kResetCommunication:
      return NmtRequest{command, frame.data[1]};
  }
  return std::nullopt;
}

CanFrame EncodeSync(std::uint32_t cob_id) {
  CanFrame f;
  f.id = cob_id;
  return f;
}

CanFrame EncodeHeartbeat(std::uint8_t node_id, NmtState state) {
  return MakeFrame(kHeartbeatBase + node_id, {static_cast<std::uint8_t>(state)});
}

std::optional<Heartbeat> DecodeHeartbeat(const CanFrame& frame) {
  if (!IsPlainDataFrame(frame) || frame.id <= kHeartbeatBase || frame.id > kHeartbeatBase + kMaxNodeId ||
      frame.dlc != 1) {
    return std::nullopt;
  }
  const auto state = static_cast<NmtState>(frame.data[0] & 0x7F);
  switch (state) {
    case NmtState::kBootUp:
    case NmtState::kStopped:
    case NmtState::kOperational:
    case NmtState::kPreOperational:
      return Heartbeat{static_cast<std::uint8_t>(frame.id - kHeartbeatBase), state};
  }
  return std::nullopt;
}

CanFrame EncodeEmergency(std::uint8_t node_id, const Emergency& emcy) {
  CanFrame f;
  f.id = kEmcyBase + node_id;
  f.dlc = 8;
  PutU16(f, 0, emcy.error_code);
  f.data[2] = emcy.error_register;
  std::copy(emcy.manufacturer.begin(), emcy.manufacturer.end(), f.data.begin() + 3);
  return f;
}

std::optional<Emergency> DecodeEmergency(const CanFrame& frame) {
  if (!IsPlainDataFrame(frame) || frame.id <= kEmcyBase || frame.id > kEmcyBase + kMaxNodeId || frame.dlc != 8) {
    return std::nullopt;
  }
  Emergency e;
  e.error_code = GetU16(frame, 0);
  e.error_register = frame.data[2];
  std::copy(frame.data.begin() + 3, frame.data.end(), e.manufacturer.begin());
  return e;
}

const char* EmergencyCodeName(std::uint16_t error_code) {
  // Specific CiA 402 codes first, then the CiA 301 classes by their top digits.
  switch (error_code) {
    case 0x0000:
      return "error reset or no error";
    case 0x8611:
      return "following error";
    case 0x8130:
      return "life guard or heartbeat error";
    case 0x8110:
      return "CAN overrun (objects lost)";
    case 0x8120:
      return "CAN in error passive mode";
    case 0x8140:
      return "recovered from bus-off";
    case 0x5441:
      return "drive disabled by external input";
    default:
      break;
  }
  switch (error_code >> 12) {
    case 0x1:
      return "generic error";
    case 0x2:
      return "current";
    case 0x3:
      return "voltage";
    case 0x4:
      return "temperature";
    case 0x5:
      return "device hardware";
    case 0x6:
      return "device software";
    case 0x7:
      return "additional modules";
    case 0x8:
      return "monitoring";
    case 0x9:
      return "external error";
    case 0xF:
      return (error_code >> 8) == 0xFF ? "device specific" : "additional functions";
    default:
      return "unknown error code";
  }
}

const char* SdoAbortText(std::uint32_t abort_code) {
  switch (abort_code) {
    case 0x05030000:
      return "toggle bit not alternated";
    case 0x05040000:
      return "SDO protocol timed out";
    case 0x05040001:
      return "client/server command specifier not valid or unknown";
    case 0x05040005:
      return "out of memory";
    case 0x06010000:
      return "unsupported access to an object";
    case 0x06010001:
      return "attempt to read a write only object";
    case 0x06010002:
      return "attempt to write a read only object";
    case 0x06020000:
      return "object does not exist in the object dictionary";
    case 0x06040041:
      return "object cannot be mapped to the PDO";
    case 0x06040042:
      return "the number and length of the objects to be mapped would exceed PDO length";
    case 0x06040043:
      return "general parameter incompatibility";
    case 0x06040047:
      return "general internal incompatibility in the device";
    case 0x06060000:
      return "access failed due to a hardware error";
    case 0x06070010:
      return "data type does not match, length of service parameter does not match";
    case 0x06070012:
      return "data type does not match, length of service parameter too high";
    case 0x06070013:
      return "data type does not match, length of service parameter too low";
    case 0x06090011:
      return "sub-index does not exist";
    case 0x06090030:
      return "invalid value for parameter";
    case 0x06090031:
      return "value of parameter written too high";
    case 0x06090032:
      return "value of parameter written too low";
    case 0x08000000:
      return "general error";
    case 0x08000020:
      return "data cannot be transferred or stored to the application";
    case 0x08000021:
      return "data cannot be transferred or stored to the application because of local control";
    case 0x08000022:
      return "data cannot be transferred or stored to the application because of the present device state";
    default:
      return "unknown abort code";
  }
}

CanFrame EncodeSdoDownloadRequest(std::uint8_t node_id, std::uint16_t index, std::uint8_t subindex, std::uint32_t value,
                                  std::uint8_t size_bytes) {
  const std::uint8_t size = std::clamp<std::uint8_t>(size_bytes, 1, 4);
  const auto command = static_cast<std::uint8_t>(0x23 | ((4 - size) << 2));
  return SdoFrame(kSdoRxBase + node_id, command, index, subindex, MaskToSize(value, size));
}

CanFrame EncodeSdoUploadRequest(std::uint8_t node_id, std::uint16_t index, std::uint8_t subindex) {
  return SdoFrame(kSdoRxBase + node_id, 0x40, index, subindex, 0);
}

CanFrame EncodeSdoDownloadResponse(std::uint8_t node_id, std::uint16_t index, std::uint8_t subindex) {
  return SdoFrame(kSdoTxBase + node_id, 0x60, index, subindex, 0);
}

CanFrame EncodeSdoUploadResponse(std::uint8_t node_id, std::uint16_t index, std::uint8_t subindex, std::uint32_t value,
                                 std::uint8_t size_bytes) {
  const std::uint8_t size = std::clamp<std::uint8_t>(size_bytes, 1, 4);
  const auto command = static_cast<std::uint8_t>(0x43 | ((4 - size) << 2));
  return SdoFrame(kSdoTxBase + node_id, command, index, subindex, MaskToSize(value, size));
}

CanFrame EncodeSdoAbort(std::uint32_t cob_id, std::uint16_t index, std::uint8_t subindex, std::uint32_t code) {
  return SdoFrame(cob_id, 0x80, index, subindex, code);
}

std::optional<SdoMessage> DecodeSdoRequest(const CanFrame& frame) {
  if (!IsPlainDataFrame(frame) || frame.id <= kSdoRxBase || frame.id > kSdoRxBase + kMaxNodeId || frame.dlc != 8) {
    return std::nullopt;
  }
  SdoMessage m = SdoHeader(frame, kSdoRxBase);
  if (m.kind == SdoKind::kAbort) return m;
  const std::uint8_t command = frame.data[0];
  if ((command & 0xE0) == 0x20 && (command & 0x02) != 0) {
    // Expedited initiate download: the value rides in the frame.
    m.kind = SdoKind::kDownload;
    m.size_bytes = ExpeditedSize(command);
    m.value = MaskToSize(GetU32(frame, 4), m.size_bytes);
  } else if ((command & 0xE0) == 0x40) {
    m.kind = SdoKind::kUpload;
  }
  return m;
}

std::optional<SdoMessage> DecodeSdoResponse(const CanFrame& frame) {
  if (!IsPlainDataFrame(frame) || frame.id <= kSdoTxBase || frame.id > kSdoTxBase + kMaxNodeId || frame.dlc != 8) {
    return std::nullopt;
  }
  SdoMessage m = SdoHeader(frame, kSdoTxBase);
  if (m.kind == SdoKind::kAbort) return m;
  const std::uint8_t command = frame.data[0];
  if (command == 0x60) {
    m.kind = SdoKind::kDownload;
  } else if ((command & 0xE0) == 0x40 && (command & 0x02) != 0) {
    m.kind = SdoKind::kUpload;
    m.size_bytes = ExpeditedSize(command);
    m.value = MaskToSize(GetU32(frame, 4), m.size_bytes);
  }
  return m;
}

const PdoObjectInfo& GetPdoObjectInfo(PdoObject object) { return kPdoObjects[static_cast<std::size_t>(object)]; }

std::optional<PdoObject> FindPdoObject(std::string_view name) {
  for (std::size_t i = 0; i < std::size(kPdoObjects); ++i) {
    if (kPdoObjects[i].name == name) return static_cast<PdoObject>(i);
  }
  return std::nullopt;
}

int PdoMapping::ByteLength() const {
  int bits = 0;
  for (int i = 0; i < entry_count; ++i) bits += GetPdoObjectInfo(entries[static_cast<std::size_t>(i)]).bits;
  return bits / 8;
}

CanFrame PackPdo(const PdoMapping& mapping, const DriveProcessData& data) {
  CanFrame f;
  f.id = mapping.cob_id;
  int at = 0;
  // Objects in mapping order, each little-endian, truncated to its width.
  for (int i = 0; i < mapping.entry_count; ++i) {
    const PdoObject object = mapping.entries[static_cast<std::size_t>(i)];
    const auto raw = static_cast<std::uint64_t>(ReadObject(data, object));
    const int bytes = GetPdoObjectInfo(object).bits / 8;
    for (int b = 0; b < bytes; ++b) f.data[At(at, b)] = static_cast<std::uint8_t>(raw >> (8 * b));
    at += bytes;
  }
  f.dlc = static_cast<std::uint8_t>(at);
  return f;
}

bool UnpackPdo(const PdoMapping& mapping, const CanFrame& frame, DriveProcessData& data) {
  if (!IsPlainDataFrame(frame) || frame.id != mapping.cob_id || frame.dlc != mapping.ByteLength()) return false;
  int at = 0;
  for (int i = 0; i < mapping.entry_count; ++i) {
    const PdoObject object = mapping.entries[static_cast<std::size_t>(i)];
    const int bytes = GetPdoObjectInfo(object).bits / 8;
    std::uint32_t raw = 0;
    for (int b = 0; b < bytes; ++b) raw |= static_cast<std::uint32_t>(frame.data[At(at, b)]) << (8 * b);
    WriteObject(data, object, raw);
    at += bytes;
  }
  return true;
}

}  // namespace foresight::drivers
