// CANopen master subset over any CanTransport: NMT, a SYNC producer, static RPDO/TPDO mappings
// from the device configuration, one expedited SDO client per node running a configure-time
// script, heartbeat consumers (a silent node is a fault) and EMCY decoding.
//
// Phases: construction and AddSdo* are configure time (they allocate); ProcessInputs and
// SendOutputs are the per-cycle path: no allocation, no blocking, no exceptions, no logging.
// One thread. The transport and the configuration must outlive the master.
#pragma once

#include "foresight/drivers/can_transport.hpp"
#include "foresight/drivers/canopen_codec.hpp"
#include "foresight/drivers/device_config.hpp"
#include "foresight/drivers/sdo_client.hpp"

#include <array>
#include <cstdint>
#include <vector>

namespace foresight::drivers {

// Faults the master sees per node (bit set).
namespace node_fault {
inline constexpr std::uint32_t kHeartbeatLost = 1u << 0;
inline constexpr std::uint32_t kEmergency = 1u << 1;
inline constexpr std::uint32_t kSdoFailed = 1u << 2;
inline constexpr std::uint32_t kPdoTimeout = 1u << 3;
inline constexpr std::uint32_t kUnexpectedBoot = 1u << 4;
}  // namespace node_fault

// One step of a node's configure script: a write, or a read whose value must match.
struct SdoStep {
  std::uint16_t index = 0;
  std::uint8_t subindex = 0;
  std::uint32_t value = 0;  // written, or expected (under expect_mask) when reading
  std::uint8_t size_bytes = 4;
  bool upload = false;
  std::uint32_t expect_mask = 0;  // read: (value read & mask) must equal (value & mask)
};

enum class ScriptState : std::uint8_t { kIdle, kRunning, kDone, kFailed };

struct NodeStatus {
  NmtState nmt_state = NmtState::kBootUp;
  bool heartbeat_seen = false;
  std::int64_t last_heartbeat_ns = 0;
  std::uint32_t faults = 0;  // node_fault bits; cleared only by ClearFaults
  Emergency last_emcy;
  std::uint32_t emcy_count = 0;
  std::uint64_t tpdo_count = 0;
  int cycles_since_tpdo = 0;
  ScriptState script = ScriptState::kIdle;
  int script_step = 0;  // the step running, or the one that failed
  SdoStatus sdo_status = SdoStatus::kIdle;
  std::uint32_t sdo_abort_code = 0;
  std::uint32_t sdo_value_read = 0;  // last value read (for a failed expectation)
};

struct MasterCounters {
  std::uint64_t frames_received = 0;
  std::uint64_t unknown_id = 0;  // frames nobody in the configuration sends (ignored)
  std::uint64_t bad_length = 0;  // known id, wrong data length (ignored)
  std::uint64_t error_frames = 0;
  std::uint64_t tpdo_received = 0;
  std::uint64_t heartbeats = 0;
  std::uint64_t emergencies = 0;
  std::uint64_t sync_sent = 0;
  std::uint64_t rpdo_sent = 0;
  std::uint64_t send_failures = 0;  // Send returned kQueueFull, kBusOff or kError
  std::uint64_t sdo_retries = 0;    // script steps sent again after a timeout
  std::uint64_t tpdo_missed = 0;    // cycles in which a node with PDOs running sent no TPDO (lost, late)
};

class CanopenMaster {
 public:
  CanopenMaster(const DeviceConfig& config, CanTransport& transport);
  CanopenMaster(const CanopenMaster&) = delete;
  CanopenMaster& operator=(const CanopenMaster&) = delete;

  int node_count() const { return static_cast<int>(nodes_.size()); }

  // Configure time: appends a step to node `node`'s SDO script.
  void AddSdoStep(int node, const SdoStep& step);
  // Starts (or restarts) the node's script from its first step.
  void StartScript(int node, std::int64_t now_ns);

  // NMT command to one node (by index) or, with node = -1, to all.
  void SendNmt(NmtCommand command, int node);
  // Heartbeat consumer on/off; arming starts the timeout from now.
  void ArmHeartbeat(int node, std::int64_t now_ns);
  void DisarmHeartbeat(int node);
  // RPDOs go out for this node only while enabled; TPDO watchdog runs only then too.
  void EnablePdos(int node, bool enabled);
  bool pdos_enabled(int node) const { return nodes_[static_cast<std::size_t>(node)].pdos_enabled; }
  void ClearFaults(int node);

  // Per cycle, RT-safe: drains the transport (dispatching TPDOs, heartbeats, EMCY, SDO responses;
  // unknown ids and bad lengths are counted and ignored), then checks heartbeat, TPDO and SDO
  // timeouts and advances the SDO scripts.
  void ProcessInputs(std::int64_t now_ns);
  // Per cycle, RT-safe: the RPDOs of PDO-enabled nodes, then SYNC (drives apply the RPDOs at
  // that SYNC and answer with their TPDOs), then flushes the transport.
  void SendOutputs();
  // Configure time: a frame with this 11-bit id (from no configured node) is an e-stop request;
  // TakeEStop() says whether one arrived since the last call. Throws std::invalid_argument for
  // an id a configured node already uses or one above 0x7FF.
  void WatchEStopId(std::uint32_t id);
  bool TakeEStop() {
    const bool seen = estop_seen_;
    estop_seen_ = false;
    return seen;
  }
  // Per cycle, RT-safe: the controller's heartbeat when due (BusConfig::master_heartbeat_ms).
  void ProduceHeartbeat(std::int64_t now_ns);

  // The node's process image: commands are written by the caller before SendOutputs, feedback
  // is written by ProcessInputs.
  DriveProcessData& data(int node) { return nodes_[static_cast<std::size_t>(node)].data; }
  const DriveProcessData& data(int node) const { return nodes_[static_cast<std::size_t>(node)].data; }
  const NodeStatus& status(int node) const { return nodes_[static_cast<std::size_t>(node)].status; }
  const MasterCounters& counters() const { return counters_; }
  const TransportStats& transport_stats() const { return transport_.stats(); }
  bool bus_off() const { return transport_.stats().state == BusState::kBusOff; }
  // TPDO watchdog: this many cycles without a TPDO from a PDO-enabled node is a fault.
  static constexpr int kPdoTimeoutCycles = 25;
  // A script step whose SDO got no answer is sent again, up to this many times in all (a request
  // or its answer lost on the bus); an abort is final.
  static constexpr int kSdoTries = 3;

 private:
  enum class Route : std::uint8_t { kNone, kTpdo, kHeartbeat, kEmcy, kSdo, kEStop };
  struct RouteEntry {
    Route route = Route::kNone;
    std::uint8_t node = 0;
    std::uint8_t pdo = 0;
  };
  struct Node {
    SdoClient sdo;
    std::vector<SdoStep> script;
    NodeStatus status;
    DriveProcessData data;
    bool heartbeat_armed = false;
    std::int64_t heartbeat_since_ns = 0;
    std::int64_t heartbeat_timeout_ns = 0;
    bool pdos_enabled = false;
    bool tpdo_this_cycle = false;
    int sdo_tries = 0;  // of the script step in flight
  };

  void Dispatch(const CanFrame& frame, std::int64_t now_ns);
  void AdvanceScript(int node, std::int64_t now_ns);
  void Send(const CanFrame& frame);

  const DeviceConfig& config_;
  CanTransport& transport_;
  std::vector<Node> nodes_;
  std::array<RouteEntry, kMaxStandardId + 1> routes_{};  // by 11-bit id, built at configure time
  MasterCounters counters_;
  std::int64_t next_heartbeat_ns_ = 0;
  bool estop_seen_ = false;
};

}  // namespace foresight::drivers
