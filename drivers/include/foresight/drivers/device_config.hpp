// The bus and device configuration (YAML): bitrate, cycle rate, and per node its role, static
// PDO mappings, heartbeat and motion limits. Configure time only: parsing allocates and throws
// DeviceConfigError whose message names the file, line, key path and what was expected.
#pragma once

#include "foresight/drivers/canopen_codec.hpp"

#include <array>
#include <cmath>
#include <cstdint>
#include <filesystem>
#include <stdexcept>
#include <string>
#include <string_view>
#include <vector>

namespace foresight::drivers {

class DeviceConfigError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

enum class NodeRole { kArmAxis, kGripper };

inline constexpr int kArmJoints = 6;

// A CiA 402 arm axis in cyclic synchronous position mode.
struct AxisConfig {
  int joint = 0;                     // 0..5, base to wrist
  double counts_per_rad = 100000.0;  // drive position units per radian
  double min_position_rad = -6.283185307179586;
  double max_position_rad = 6.283185307179586;
  double max_velocity_rad_s = 3.14;
  double max_acceleration_rad_s2 = 8.0;
  double following_error_limit_rad = 0.1;  // written to the drive's 0x6065
};

// A CiA 402 gripper in profile position mode. Opening 0 = closed, stroke_mm = fully open.
struct GripperConfig {
  double counts_per_mm = 1000.0;
  double stroke_mm = 85.0;
  double rated_force_n = 235.0;          // max_torque 1000 per mille
  double profile_velocity_mm_s = 150.0;  // written to the drive's 0x6081
  double grasp_margin_mm = 2.0;          // stopping this much short of the target is a grasp
  int settle_cycles = 10;                // cycles without motion that count as stopped
};

struct NodeConfig {
  std::string name;
  std::uint8_t node_id = 0;
  NodeRole role = NodeRole::kArmAxis;
  int heartbeat_period_ms = 100;   // producer time written to the drive's 0x1017
  int heartbeat_timeout_ms = 250;  // consumer: silence this long is a fault
  std::vector<PdoMapping> rpdos;   // master -> drive, applied at SYNC
  std::vector<PdoMapping> tpdos;   // drive -> master, sent on SYNC
  AxisConfig axis;                 // role kArmAxis
  GripperConfig gripper;           // role kGripper
};

struct BusConfig {
  double bitrate_bps = 1'000'000.0;
  double cycle_rate_hz = 250.0;
  std::uint32_t sync_cob_id = kSyncCobId;
  int sdo_timeout_ms = 100;
  // The controller's own heartbeat (CiA 301 producer, node id master_node_id). Each drive consumes
  // it (1016h sub 1, written at configure) and quick-stops when it falls silent this long, so a
  // controller that dies leaves no arm moving. 0: the drives do not watch the controller.
  std::uint8_t master_node_id = 0x7F;
  int master_heartbeat_ms = 20;
  int master_heartbeat_timeout_ms = 100;
  std::int64_t CyclePeriodNs() const { return std::llround(1e9 / cycle_rate_hz); }
};

struct ArmConfig {
  double tool_length_m = 0.174;  // flange to tool centre point along the flange z axis
};

// Six arm axes (one per joint) and at most one gripper.
struct DeviceConfig {
  BusConfig bus;
  ArmConfig arm;
  std::vector<NodeConfig> nodes;

  // Index into `nodes` of the axis driving `joint`, or of the gripper (-1 when none).
  int AxisNode(int joint) const;
  int GripperNode() const;
};

// Parses YAML text; `source_name` prefixes every error ("drives.yaml:12:7: nodes[2].node_id: ...").
DeviceConfig ParseDeviceConfig(std::string_view yaml_text, std::string_view source_name);
// Reads and parses a file; an unreadable file is a DeviceConfigError naming the path.
DeviceConfig LoadDeviceConfig(const std::filesystem::path& path);

}  // namespace foresight::drivers
