#include "foresight/drivers/device_config.hpp"
#include "foresight/drivers/yaml_reader.hpp"

#include <yaml-cpp/yaml.h>

#include <charconv>
#include <cmath>
#include <fstream>
#include <initializer_list>
#include <map>
#include <sstream>

namespace foresight::drivers {
namespace {

using Reader = YamlReader<DeviceConfigError>;

std::string Hex(std::uint32_t v) {
  std::ostringstream out;
  out << "0x" << std::hex << std::uppercase << v;
  return out.str();
}

PdoMapping ReadPdo(const Reader& r, const YAML::Node& node, const std::string& path) {
  r.CheckKeys(node, path, {"cob_id", "map"});
  PdoMapping pdo;
  pdo.cob_id =
      static_cast<std::uint32_t>(r.Integer(r.Required(node, path, "cob_id"), path + ".cob_id", 0x181, 0x57F, true));
  const YAML::Node map = r.Required(node, path, "map");
  if (!map.IsSequence() || map.size() == 0) r.Fail(map, path + ".map", "expected a non-empty list of object names");
  int bits = 0;
  for (std::size_t i = 0; i < map.size(); ++i) {
    const std::string entry_path = path + ".map[" + std::to_string(i) + "]";
    const auto object = FindPdoObject(map[i].IsScalar() ? map[i].Scalar() : std::string());
    if (!object) {
      r.Fail(map[i], entry_path,
             "unknown object '" + Reader::Text(map[i]) +
                 "' (expected controlword, modes_of_operation, target_position, max_torque, statusword, "
                 "modes_of_operation_display, position_actual, velocity_actual or torque_actual)");
    }
    if (pdo.entry_count == kMaxPdoEntries) r.Fail(map[i], entry_path, "more than 8 objects in one PDO");
    pdo.entries[static_cast<std::size_t>(pdo.entry_count++)] = *object;
    bits += GetPdoObjectInfo(*object).bits;
  }
  if (bits > 64) r.Fail(map, path + ".map", "maps " + std::to_string(bits / 8) + " bytes, a PDO carries at most 8");
  return pdo;
}

bool Maps(const std::vector<PdoMapping>& pdos, PdoObject object) {
  for (const PdoMapping& pdo : pdos) {
    for (int i = 0; i < pdo.entry_count; ++i) {
      if (pdo.entries[static_cast<std::size_t>(i)] == object) return true;
    }
  }
  return false;
}

NodeConfig ReadNode(const Reader& r, const YAML::Node& node, const std::string& path) {
  r.CheckKeys(node, path,
              {"name", "node_id", "role", "heartbeat_period_ms", "heartbeat_timeout_ms", "rpdo", "tpdo", "joint",
               "counts_per_rad", "position_limits_rad", "max_velocity_rad_s", "max_acceleration_rad_s2",
               "following_error_limit_rad", "counts_per_mm", "stroke_mm", "rated_force_n", "profile_velocity_mm_s",
               "grasp_margin_mm", "settle_cycles"});
  NodeConfig n;
  const YAML::Node name = r.Required(node, path, "name");
  if (!name.IsScalar() || name.Scalar().empty()) r.Fail(name, path + ".name", "expected a non-empty name");
  n.name = name.Scalar();
  n.node_id = static_cast<std::uint8_t>(r.Integer(r.Required(node, path, "node_id"), path + ".node_id", 1, 127));
  const YAML::Node role = r.Required(node, path, "role");
  if (role.IsScalar() && role.Scalar() == "arm_axis") {
    n.role = NodeRole::kArmAxis;
  } else if (role.IsScalar() && role.Scalar() == "gripper") {
    n.role = NodeRole::kGripper;
  } else {
    r.Fail(role, path + ".role", "expected arm_axis or gripper, got '" + Reader::Text(role) + "'");
  }
  r.Optional(node, "heartbeat_period_ms", [&](const YAML::Node& v) {
    n.heartbeat_period_ms = static_cast<int>(r.Integer(v, path + ".heartbeat_period_ms", 10, 10000));
  });
  n.heartbeat_timeout_ms = n.heartbeat_period_ms * 5 / 2;
  r.Optional(node, "heartbeat_timeout_ms", [&](const YAML::Node& v) {
    // Loss must be detected before three periods pass, and a late frame must not trip it.
    n.heartbeat_timeout_ms = static_cast<int>(
        r.Integer(v, path + ".heartbeat_timeout_ms", n.heartbeat_period_ms + 1, 3 * n.heartbeat_period_ms - 1));
  });
  // PDO lists.
  for (const char* key : {"rpdo", "tpdo"}) {
    const YAML::Node list = r.Required(node, path, key);
    if (!list.IsSequence() || list.size() == 0) r.Fail(list, path + "." + key, "expected a non-empty list of PDOs");
    for (std::size_t i = 0; i < list.size(); ++i) {
      PdoMapping pdo = ReadPdo(r, list[i], path + "." + key + "[" + std::to_string(i) + "]");
      (key[0] == 'r' ? n.rpdos : n.tpdos).push_back(pdo);
    }
  }
  // Role-specific parameters.
  if (n.role == NodeRole::kArmAxis) {
    AxisConfig& a = n.axis;
    a.joint = static_cast<int>(r.Integer(r.Required(node, path, "joint"), path + ".joint", 0, kArmJoints - 1));
    r.Optional(node, "counts_per_rad",
               [&](const YAML::Node& v) { a.counts_per_rad = r.Number(v, path + ".counts_per_rad", 1.0, 1e8); });
    r.Optional(node, "position_limits_rad", [&](const YAML::Node& v) {
      if (!v.IsSequence() || v.size() != 2) r.Fail(v, path + ".position_limits_rad", "expected [min, max]");
      a.min_position_rad = r.Number(v[0], path + ".position_limits_rad[0]", -20.0, 20.0);
      a.max_position_rad = r.Number(v[1], path + ".position_limits_rad[1]", a.min_position_rad, 20.0);
    });
    r.Optional(node, "max_velocity_rad_s", [&](const YAML::Node& v) {
      a.max_velocity_rad_s = r.Number(v, path + ".max_velocity_rad_s", 0.01, 10.0);
    });
    r.Optional(node, "max_acceleration_rad_s2", [&](const YAML::Node& v) {
      a.max_acceleration_rad_s2 = r.Number(v, path + ".max_acceleration_rad_s2", 0.01, 100.0);
    });
    r.Optional(node, "following_error_limit_rad", [&](const YAML::Node& v) {
      a.following_error_limit_rad = r.Number(v, path + ".following_error_limit_rad", 0.001, 1.0);
    });
  } else {
    GripperConfig& g = n.gripper;
    r.Optional(node, "counts_per_mm",
               [&](const YAML::Node& v) { g.counts_per_mm = r.Number(v, path + ".counts_per_mm", 1.0, 1e6); });
    r.Optional(node, "stroke_mm",
               [&](const YAML::Node& v) { g.stroke_mm = r.Number(v, path + ".stroke_mm", 1.0, 500.0); });
    r.Optional(node, "rated_force_n",
               [&](const YAML::Node& v) { g.rated_force_n = r.Number(v, path + ".rated_force_n", 1.0, 5000.0); });
    r.Optional(node, "profile_velocity_mm_s", [&](const YAML::Node& v) {
      g.profile_velocity_mm_s = r.Number(v, path + ".profile_velocity_mm_s", 1.0, 1000.0);
    });
    r.Optional(node, "grasp_margin_mm",
               [&](const YAML::Node& v) { g.grasp_margin_mm = r.Number(v, path + ".grasp_margin_mm", 0.1, 50.0); });
    r.Optional(node, "settle_cycles", [&](const YAML::Node& v) {
      g.settle_cycles = static_cast<int>(r.Integer(v, path + ".settle_cycles", 1, 1000));
    });
  }
  // The objects each role cannot work without.
  const bool gripper = n.role == NodeRole::kGripper;
  const std::pair<PdoObject, bool> needed[] = {{PdoObject::kControlword, true},
                                               {PdoObject::kTargetPosition, true},
                                               {PdoObject::kStatusword, false},
                                               {PdoObject::kPositionActual, false}};
  for (const auto& [object, in_rpdo] : needed) {
    if (!Maps(in_rpdo ? n.rpdos : n.tpdos, object)) {
      r.Fail(node, path,
             std::string("role ") + (gripper ? "gripper" : "arm_axis") + " needs '" +
                 std::string(GetPdoObjectInfo(object).name) + "' mapped in a " + (in_rpdo ? "RPDO" : "TPDO"));
    }
  }
  if (gripper && !Maps(n.rpdos, PdoObject::kMaxTorque)) {
    r.Fail(node, path, "role gripper needs 'max_torque' mapped in a RPDO (the force limit)");
  }
  return n;
}

}  // namespace

int DeviceConfig::AxisNode(int joint) const {
  for (std::size_t i = 0; i < nodes.size(); ++i) {
    if (nodes[i].role == NodeRole::kArmAxis && nodes[i].axis.joint == joint) return static_cast<int>(i);
  }
  return -1;
}

int DeviceConfig::GripperNode() const {
  for (std::size_t i = 0; i < nodes.size(); ++i) {
    if (nodes[i].role == NodeRole::kGripper) return static_cast<int>(i);
  }
  return -1;
}

DeviceConfig ParseDeviceConfig(std::string_view yaml_text, std::string_view source_name) {
  const Reader r(source_name);
  const YAML::Node root = r.Load(yaml_text);
  if (!root.IsMap()) r.Fail(root, "(top level)", "expected a mapping with keys bus, arm, nodes");
  r.CheckKeys(root, "(top level)", {"bus", "arm", "nodes"});
  DeviceConfig config;

  // bus: bitrate, cycle rate, SYNC id, SDO timeout.
  const YAML::Node bus = r.Required(root, "(top level)", "bus");
  r.CheckKeys(bus, "bus",
              {"bitrate_bps", "cycle_rate_hz", "sync_cob_id", "sdo_timeout_ms", "master_node_id", "master_heartbeat_ms",
               "master_heartbeat_timeout_ms"});
  r.Optional(bus, "master_node_id", [&](const YAML::Node& v) {
    config.bus.master_node_id = static_cast<std::uint8_t>(r.Integer(v, "bus.master_node_id", 1, 127));
  });
  r.Optional(bus, "master_heartbeat_ms", [&](const YAML::Node& v) {
    config.bus.master_heartbeat_ms = static_cast<int>(r.Integer(v, "bus.master_heartbeat_ms", 1, 1000));
  });
  r.Optional(bus, "master_heartbeat_timeout_ms", [&](const YAML::Node& v) {
    config.bus.master_heartbeat_timeout_ms =
        static_cast<int>(r.Integer(v, "bus.master_heartbeat_timeout_ms", 0, 10000));
  });
  config.bus.bitrate_bps =
      static_cast<double>(r.Integer(r.Required(bus, "bus", "bitrate_bps"), "bus.bitrate_bps", 10000, 1000000));
  config.bus.cycle_rate_hz = r.Number(r.Required(bus, "bus", "cycle_rate_hz"), "bus.cycle_rate_hz", 1.0, 8000.0);
  r.Optional(bus, "sync_cob_id", [&](const YAML::Node& v) {
    config.bus.sync_cob_id = static_cast<std::uint32_t>(r.Integer(v, "bus.sync_cob_id", 0x001, 0x7FF, true));
  });
  r.Optional(bus, "sdo_timeout_ms", [&](const YAML::Node& v) {
    config.bus.sdo_timeout_ms = static_cast<int>(r.Integer(v, "bus.sdo_timeout_ms", 1, 10000));
  });

  // arm: tool geometry.
  r.Optional(root, "arm", [&](const YAML::Node& arm) {
    r.CheckKeys(arm, "arm", {"tool_length_m"});
    r.Optional(arm, "tool_length_m",
               [&](const YAML::Node& v) { config.arm.tool_length_m = r.Number(v, "arm.tool_length_m", 0.0, 0.5); });
  });

  // nodes, then the checks across nodes: unique ids, names and COB-IDs, one axis per joint.
  const YAML::Node nodes = r.Required(root, "(top level)", "nodes");
  if (!nodes.IsSequence()) r.Fail(nodes, "nodes", "expected a list of nodes");
  std::map<std::uint32_t, std::string> cob_owner;
  cob_owner[config.bus.sync_cob_id] = "bus.sync_cob_id";
  for (std::size_t i = 0; i < nodes.size(); ++i) {
    const std::string path = "nodes[" + std::to_string(i) + "]";
    NodeConfig node = ReadNode(r, nodes[i], path);
    for (std::size_t j = 0; j < config.nodes.size(); ++j) {
      const std::string other = "nodes[" + std::to_string(j) + "]";
      if (config.nodes[j].node_id == node.node_id) {
        r.Fail(nodes[i]["node_id"], path + ".node_id",
               "node id " + std::to_string(node.node_id) + " already used by " + other);
      }
      if (config.nodes[j].name == node.name)
        r.Fail(nodes[i]["name"], path + ".name", "name '" + node.name + "' already used by " + other);
      if (node.role == NodeRole::kArmAxis && config.nodes[j].role == NodeRole::kArmAxis &&
          config.nodes[j].axis.joint == node.axis.joint) {
        r.Fail(nodes[i]["joint"], path + ".joint",
               "joint " + std::to_string(node.axis.joint) + " already driven by " + other);
      }
      if (node.role == NodeRole::kGripper && config.nodes[j].role == NodeRole::kGripper) {
        r.Fail(nodes[i]["role"], path + ".role", "a second gripper (the first is " + other + ")");
      }
    }
    for (const char* key : {"rpdo", "tpdo"}) {
      const auto& pdos = key[0] == 'r' ? node.rpdos : node.tpdos;
      for (std::size_t k = 0; k < pdos.size(); ++k) {
        const std::string pdo_path = path + "." + key + "[" + std::to_string(k) + "].cob_id";
        const auto [it, inserted] = cob_owner.emplace(pdos[k].cob_id, pdo_path);
        if (!inserted) {
          r.Fail(nodes[i][key][k]["cob_id"], pdo_path,
                 "COB-ID " + Hex(pdos[k].cob_id) + " already used by " + it->second);
        }
      }
    }
    config.nodes.push_back(std::move(node));
  }
  for (int joint = 0; joint < kArmJoints; ++joint) {
    if (config.AxisNode(joint) < 0) r.Fail(nodes, "nodes", "no arm_axis node drives joint " + std::to_string(joint));
  }
  return config;
}

DeviceConfig LoadDeviceConfig(const std::filesystem::path& path) {
  return ParseDeviceConfig(Reader::ReadFile(path, "device configuration"), path.string());
}

}  // namespace foresight::drivers
