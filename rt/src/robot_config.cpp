#include "foresight/rt/robot_config.hpp"

#include "foresight/drivers/yaml_reader.hpp"

#include <fstream>
#include <sstream>
#include <system_error>

namespace foresight::rt {
namespace {

using Reader = drivers::YamlReader<RobotConfigError>;

Eigen::Vector3d Vector3(const Reader& r, const YAML::Node& node, const std::string& path, double limit) {
  if (!node.IsSequence() || node.size() != 3) r.Fail(node, path, "expected [x, y, z]");
  Eigen::Vector3d v;
  for (int i = 0; i < 3; ++i) v[i] = r.Number(node[static_cast<std::size_t>(i)], path, -limit, limit);
  return v;
}

bool Boolean(const Reader& r, const YAML::Node& node, const std::string& path) {
  if (!node.IsScalar() || (node.Scalar() != "true" && node.Scalar() != "false"))
    r.Fail(node, path, "expected true or false");
  return node.Scalar() == "true";
}

void ReadCycle(const Reader& r, const YAML::Node& n, RealtimeOptions* o) {
  r.CheckKeys(n, "cycle", {"fifo_priority", "cpu", "lock_memory"});
  o->fifo_priority = static_cast<int>(r.Integer(r.Required(n, "cycle", "fifo_priority"), "cycle.fifo_priority", 0, 99));
  r.Optional(n, "cpu", [&](const YAML::Node& v) { o->cpu = static_cast<int>(r.Integer(v, "cycle.cpu", -1, 1023)); });
  r.Optional(n, "lock_memory", [&](const YAML::Node& v) { o->lock_memory = Boolean(r, v, "cycle.lock_memory"); });
}

void ReadMission(const Reader& r, const YAML::Node& n, MissionConfig* m) {
  const std::string p = "mission";
  r.CheckKeys(n, p,
              {"safe_height_m", "grasp_height_m", "push_speed_m_s", "grasp_force_n", "home_B_m", "home_yaw_rad",
               "max_actions", "step_timeout_s", "world_in_base"});
  m->safe_height_m = r.Number(r.Required(n, p, "safe_height_m"), p + ".safe_height_m", 0.05, 0.5);
  m->grasp_height_m = r.Number(r.Required(n, p, "grasp_height_m"), p + ".grasp_height_m", 0.0, 0.05);
  m->push_speed_m_s = r.Number(r.Required(n, p, "push_speed_m_s"), p + ".push_speed_m_s", 0.001, 0.25);
  m->grasp_force_n = r.Number(r.Required(n, p, "grasp_force_n"), p + ".grasp_force_n", 1.0, 235.0);
  m->home_B_m = Vector3(r, r.Required(n, p, "home_B_m"), p + ".home_B_m", 1.0);
  m->home_yaw_rad = r.Number(r.Required(n, p, "home_yaw_rad"), p + ".home_yaw_rad", -3.15, 3.15);
  m->max_actions = static_cast<int>(r.Integer(r.Required(n, p, "max_actions"), p + ".max_actions", 1, 100));
  m->step_timeout_ns =
      static_cast<std::int64_t>(1e9 * r.Number(r.Required(n, p, "step_timeout_s"), p + ".step_timeout_s", 1.0, 600.0));
  const YAML::Node w = r.Required(n, p, "world_in_base");
  r.CheckKeys(w, p + ".world_in_base", {"x_m", "y_m", "yaw_rad"});
  m->p_BW_m.x() = r.Number(r.Required(w, p + ".world_in_base", "x_m"), p + ".world_in_base.x_m", -2.0, 2.0);
  m->p_BW_m.y() = r.Number(r.Required(w, p + ".world_in_base", "y_m"), p + ".world_in_base.y_m", -2.0, 2.0);
  m->yaw_BW_rad = r.Number(r.Required(w, p + ".world_in_base", "yaw_rad"), p + ".world_in_base.yaw_rad", -3.15, 3.15);
}

void ReadPlanner(const Reader& r, const YAML::Node& n, RobotConfig* c) {
  r.CheckKeys(n, "planner", {"kind", "budget_ms", "threads", "grasp_threshold"});
  const YAML::Node kind = r.Required(n, "planner", "kind");
  if (!kind.IsScalar()) r.Fail(kind, "planner.kind", "expected mcts, greedy, grasp-only or vft150");
  const std::string& k = kind.Scalar();
  if (k != "mcts" && k != "greedy" && k != "grasp-only" && k != "vft150") {
    r.Fail(kind, "planner.kind", "expected mcts, greedy, grasp-only or vft150, got '" + k + "'");
  }
  c->planner = k;
  c->budget_ms = r.Number(r.Required(n, "planner", "budget_ms"), "planner.budget_ms", 1.0, 600000.0);
  c->threads = static_cast<int>(r.Integer(r.Required(n, "planner", "threads"), "planner.threads", 1, 64));
  c->grasp_threshold = r.Number(r.Required(n, "planner", "grasp_threshold"), "planner.grasp_threshold", 0.0, 1.0);
}

void ReadSelfCheck(const Reader& r, const YAML::Node& n, CameraSourceConfig::SelfCheck* s) {
  r.CheckKeys(n, "camera.self_check", {"correct", "warn_tilt_deg", "warn_height_mm"});
  r.Optional(n, "correct", [&](const YAML::Node& v) { s->correct = Boolean(r, v, "camera.self_check.correct"); });
  r.Optional(n, "warn_tilt_deg", [&](const YAML::Node& v) {
    s->warn_tilt_deg = r.Number(v, "camera.self_check.warn_tilt_deg", 0.0, 10.0);
  });
  r.Optional(n, "warn_height_mm", [&](const YAML::Node& v) {
    s->warn_height_m = 1e-3 * r.Number(v, "camera.self_check.warn_height_mm", 0.0, 100.0);
  });
}

void ReadCamera(const Reader& r, const YAML::Node& n, const std::filesystem::path& base_dir, CameraSourceConfig* c) {
  r.CheckKeys(n, "camera", {"source", "segment", "directory", "watchdog_ms", "held_min_top_m", "self_check"});
  const YAML::Node source = r.Required(n, "camera", "source");
  if (!source.IsScalar() || (source.Scalar() != "shm" && source.Scalar() != "replay")) {
    r.Fail(source, "camera.source", "expected shm or replay, got '" + Reader::Text(source) + "'");
  }
  c->kind = source.Scalar() == "shm" ? CameraSourceConfig::Kind::kShm : CameraSourceConfig::Kind::kReplay;
  if (c->kind == CameraSourceConfig::Kind::kShm) {
    const YAML::Node segment = r.Required(n, "camera", "segment");
    if (!segment.IsScalar() || segment.Scalar().size() < 2 || segment.Scalar()[0] != '/' ||
        segment.Scalar().find('/', 1) != std::string::npos) {
      r.Fail(segment, "camera.segment", "expected a shared-memory name like /foresight-camera");
    }
    c->segment = segment.Scalar();
  } else {
    const YAML::Node dir = r.Required(n, "camera", "directory");
    if (!dir.IsScalar() || dir.Scalar().empty()) r.Fail(dir, "camera.directory", "expected a directory");
    c->directory = base_dir / dir.Scalar();
  }
  c->watchdog_ms = r.Number(r.Required(n, "camera", "watchdog_ms"), "camera.watchdog_ms", 10.0, 60000.0);
  r.Optional(n, "held_min_top_m",
             [&](const YAML::Node& v) { c->held_min_top_m = r.Number(v, "camera.held_min_top_m", 0.0, 1.0); });
  r.Optional(n, "self_check", [&](const YAML::Node& v) { ReadSelfCheck(r, v, &c->self_check); });
}

}  // namespace

RobotConfig ParseRobotConfig(std::string_view yaml_text, std::string_view source_name,
                             const std::filesystem::path& base_dir) {
  const Reader r(source_name);
  const YAML::Node root = r.Load(yaml_text);
  const std::string top = "(top level)";
  if (!root.IsMap()) r.Fail(root, top, "expected a mapping");
  r.CheckKeys(root, top,
              {"devices", "push_params", "can", "cycle", "mission", "tool_box", "planner", "camera", "estop"});
  RobotConfig c;
  auto path_of = [&](const char* key) {
    const YAML::Node v = r.Required(root, top, key);
    if (!v.IsScalar() || v.Scalar().empty()) r.Fail(v, key, "expected a file name");
    std::filesystem::path file = base_dir / v.Scalar();
    std::error_code error;  // a name the file system refuses (too long) is no such file either
    if (!std::filesystem::is_regular_file(file, error)) r.Fail(v, key, "no such file: " + file.string());
    return file;
  };
  c.devices_path = path_of("devices");
  c.push_params_path = path_of("push_params");
  const YAML::Node can = r.Required(root, top, "can");
  r.CheckKeys(can, "can", {"interface"});
  const YAML::Node iface = r.Required(can, "can", "interface");
  if (!iface.IsScalar() || iface.Scalar().empty() || iface.Scalar().size() > 15) {
    r.Fail(iface, "can.interface",
           "expected an interface name (at most 15 characters), got '" + Reader::Text(iface) + "'");
  }
  c.can_interface = iface.Scalar();
  ReadCycle(r, r.Required(root, top, "cycle"), &c.controller.realtime);
  ReadMission(r, r.Required(root, top, "mission"), &c.controller.mission);
  const YAML::Node box = r.Required(root, top, "tool_box");
  r.CheckKeys(box, "tool_box", {"min_m", "max_m"});
  c.controller.control.tool_box.min_m = Vector3(r, r.Required(box, "tool_box", "min_m"), "tool_box.min_m", 2.0);
  c.controller.control.tool_box.max_m = Vector3(r, r.Required(box, "tool_box", "max_m"), "tool_box.max_m", 2.0);
  if (!(c.controller.control.tool_box.min_m.array() < c.controller.control.tool_box.max_m.array()).all()) {
    r.Fail(box, "tool_box", "min_m must be below max_m on every axis");
  }
  ReadPlanner(r, r.Required(root, top, "planner"), &c);
  ReadCamera(r, r.Required(root, top, "camera"), base_dir, &c.camera);
  r.Optional(root, "estop", [&](const YAML::Node& e) {
    r.CheckKeys(e, "estop", {"can_id"});
    c.controller.estop_can_id =
        static_cast<std::uint32_t>(r.Integer(r.Required(e, "estop", "can_id"), "estop.can_id", 0x001, 0x7FF, true));
  });
  try {
    c.controller.devices = drivers::LoadDeviceConfig(c.devices_path);
  } catch (const drivers::DeviceConfigError& e) {
    throw RobotConfigError(std::string(source_name) + ": devices: " + e.what());
  }
  return c;
}

CameraObserverConfig CameraObserverSettings(const CameraSourceConfig& camera, double object_margin_m) {
  CameraObserverConfig c;
  c.max_wait_ns = static_cast<std::int64_t>(1e6 * camera.watchdog_ms);
  c.held_min_top_m = camera.held_min_top_m;
  c.perception.table_plane.correct = camera.self_check.correct;
  c.perception.table_plane.warn_tilt_deg = camera.self_check.warn_tilt_deg;
  c.perception.table_plane.warn_height_m = camera.self_check.warn_height_m;
  c.object_margin_m = object_margin_m;
  return c;
}

RobotConfig LoadRobotConfig(const std::filesystem::path& path) {
  return ParseRobotConfig(Reader::ReadFile(path, "robot configuration"), path.string(), path.parent_path());
}

}  // namespace foresight::rt
