// CANopen (CiA 301) and CiA 402 frame codecs: pure functions from values to frames and back,
// with no I/O and no allocation, tested alone (Drake's codec/transport split). Multi-byte
// CANopen values are little-endian on the wire.
#pragma once

#include "foresight/drivers/can_frame.hpp"

#include <array>
#include <cstdint>
#include <optional>
#include <string_view>

namespace foresight::drivers {

// Predefined connection set (CiA 301): function code base, plus node id where it applies.
inline constexpr std::uint32_t kNmtCobId = 0x000;
inline constexpr std::uint32_t kSyncCobId = 0x080;
inline constexpr std::uint32_t kEmcyBase = 0x080;
inline constexpr std::uint32_t kSdoTxBase = 0x580;  // server -> client (responses)
inline constexpr std::uint32_t kSdoRxBase = 0x600;  // client -> server (requests)
inline constexpr std::uint32_t kHeartbeatBase = 0x700;
inline constexpr std::uint8_t kMaxNodeId = 127;

// ---- NMT ----------------------------------------------------------------------------------
enum class NmtCommand : std::uint8_t {
  kStart = 0x01,
  kStop = 0x02,
  kEnterPreOperational = 0x80,
  kResetNode = 0x81,
  kResetCommunication = 0x82,
};

// NMT state as carried in heartbeats.
enum class NmtState : std::uint8_t {
  kBootUp = 0x00,
  kStopped = 0x04,
  kOperational = 0x05,
  kPreOperational = 0x7F,
};

const char* NmtStateName(NmtState state);

// NMT command to one node (1..127) or to all (node 0).
CanFrame EncodeNmt(NmtCommand command, std::uint8_t node_id);
// Decodes an NMT command frame; nullopt when it is not one (wrong id or length, unknown command).
struct NmtRequest {
  NmtCommand command;
  std::uint8_t node_id;
};
std::optional<NmtRequest> DecodeNmt(const CanFrame& frame);

// ---- SYNC, heartbeat, EMCY ------------------------------------------------------------------
CanFrame EncodeSync(std::uint32_t cob_id = kSyncCobId);
CanFrame EncodeHeartbeat(std::uint8_t node_id, NmtState state);
// Node id and state of a heartbeat frame; nullopt when it is not a 1-byte heartbeat.
struct Heartbeat {
  std::uint8_t node_id;
  NmtState state;
};
std::optional<Heartbeat> DecodeHeartbeat(const CanFrame& frame);

struct Emergency {
  std::uint16_t error_code = 0;     // 0x0000: error reset / no error
  std::uint8_t error_register = 0;  // object 0x1001
  std::array<std::uint8_t, 5> manufacturer{};
};
CanFrame EncodeEmergency(std::uint8_t node_id, const Emergency& emcy);
// nullopt unless id is 0x81..0xFF and the frame carries 8 bytes.
std::optional<Emergency> DecodeEmergency(const CanFrame& frame);
// The error-code class (CiA 301 table 21, CiA 402 codes such as 0x8611 following error).
const char* EmergencyCodeName(std::uint16_t error_code);

// ---- SDO (expedited transfers only: values of 1..4 bytes) ----------------------------------
inline constexpr std::uint32_t kSdoAbortTimeout = 0x05040000;
inline constexpr std::uint32_t kSdoAbortCommandInvalid = 0x05040001;
inline constexpr std::uint32_t kSdoAbortReadOnly = 0x06010002;
inline constexpr std::uint32_t kSdoAbortNoObject = 0x06020000;
inline constexpr std::uint32_t kSdoAbortLengthMismatch = 0x06070010;
inline constexpr std::uint32_t kSdoAbortNoSubindex = 0x06090011;
inline constexpr std::uint32_t kSdoAbortValueRange = 0x06090030;

// Text of a CiA 301 abort code ("unknown abort code" for others).
const char* SdoAbortText(std::uint32_t abort_code);

enum class SdoKind : std::uint8_t {
  kDownload,  // write request (client) / write confirmation (server)
  kUpload,    // read request (client) / read response with value (server)
  kAbort,
  kUnsupported,  // segmented or block transfer, or a malformed frame
};

struct SdoMessage {
  SdoKind kind = SdoKind::kUnsupported;
  std::uint8_t node_id = 0;
  std::uint16_t index = 0;
  std::uint8_t subindex = 0;
  std::uint32_t value = 0;      // download request / upload response value; abort code for kAbort
  std::uint8_t size_bytes = 0;  // 1..4 where the frame says, 0 where it does not
};

// Client -> server requests (id 0x600 + node).
CanFrame EncodeSdoDownloadRequest(std::uint8_t node_id, std::uint16_t index, std::uint8_t subindex, std::uint32_t value,
                                  std::uint8_t size_bytes);
CanFrame EncodeSdoUploadRequest(std::uint8_t node_id, std::uint16_t index, std::uint8_t subindex);
// Server -> client responses (id 0x580 + node).
CanFrame EncodeSdoDownloadResponse(std::uint8_t node_id, std::uint16_t index, std::uint8_t subindex);
CanFrame EncodeSdoUploadResponse(std::uint8_t node_id, std::uint16_t index, std::uint8_t subindex, std::uint32_t value,
                                 std::uint8_t size_bytes);
// Abort in either direction: `cob_id` is 0x600 + node (client) or 0x580 + node (server).
CanFrame EncodeSdoAbort(std::uint32_t cob_id, std::uint16_t index, std::uint8_t subindex, std::uint32_t code);
// Decodes a request (id 0x601..0x67F) or a response (0x581..0x5FF); nullopt for other ids or
// a length other than 8.
std::optional<SdoMessage> DecodeSdoRequest(const CanFrame& frame);
std::optional<SdoMessage> DecodeSdoResponse(const CanFrame& frame);

// ---- PDO: CiA 402 process data and static mappings -------------------------------------------
// The objects a PDO of ours may map, with their dictionary entries.
enum class PdoObject : std::uint8_t {
  kControlword,              // 0x6040:00 u16
  kModesOfOperation,         // 0x6060:00 i8
  kTargetPosition,           // 0x607A:00 i32
  kMaxTorque,                // 0x6072:00 u16, per mille of rated torque (force for the gripper)
  kStatusword,               // 0x6041:00 u16
  kModesOfOperationDisplay,  // 0x6061:00 i8
  kPositionActual,           // 0x6064:00 i32
  kVelocityActual,           // 0x606C:00 i32
  kTorqueActual,             // 0x6077:00 i16, per mille
};

struct PdoObjectInfo {
  std::string_view name;  // the name used in YAML device configurations
  std::uint16_t index;
  std::uint8_t subindex;
  std::uint8_t bits;
  bool is_signed;
};
const PdoObjectInfo& GetPdoObjectInfo(PdoObject object);
// Looks an object up by its YAML name; nullopt when unknown.
std::optional<PdoObject> FindPdoObject(std::string_view name);

inline constexpr int kMaxPdoEntries = 8;

// One static PDO: its COB-ID and the objects it carries, in order.
struct PdoMapping {
  std::uint32_t cob_id = 0;
  int entry_count = 0;
  std::array<PdoObject, kMaxPdoEntries> entries{};
  int ByteLength() const;
};

// The process image of one CiA 402 drive: commands (master -> drive) and feedback.
struct DriveProcessData {
  std::uint16_t controlword = 0;
  std::int8_t modes_of_operation = 0;
  std::int32_t target_position = 0;
  std::uint16_t max_torque = 0;
  std::uint16_t statusword = 0;
  std::int8_t modes_of_operation_display = 0;
  std::int32_t position_actual = 0;
  std::int32_t velocity_actual = 0;
  std::int16_t torque_actual = 0;
};

// Packs the mapped objects of `data` into a PDO frame.
CanFrame PackPdo(const PdoMapping& mapping, const DriveProcessData& data);
// Unpacks a PDO frame into the mapped objects of `data`; false (data untouched) when the id or
// the length does not match the mapping.
bool UnpackPdo(const PdoMapping& mapping, const CanFrame& frame, DriveProcessData& data);

}  // namespace foresight::drivers
