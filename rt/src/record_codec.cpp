#include "foresight/rt/record_codec.hpp"

#include <nlohmann/json.hpp>

#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>
#include <type_traits>
#include <vector>

namespace foresight::rt {
namespace {

using nlohmann::json;

// A double that reads back bit for bit (nlohmann writes finite doubles round-trip exact).
json Num(double v) {
  if (std::isnan(v)) return "nan";
  if (std::isinf(v)) return v > 0 ? "inf" : "-inf";
  return v;
}

const json& At(const json& j, const char* key) {
  if (!j.is_object() || !j.contains(key)) throw std::runtime_error(std::string("run log: missing key '") + key + "'");
  return j.at(key);
}

double ToNum(const json& v, const char* key) {
  if (v.is_number()) return v.get<double>();
  if (v.is_string()) {
    const std::string s = v.get<std::string>();
    if (s == "nan") return std::numeric_limits<double>::quiet_NaN();
    if (s == "inf") return std::numeric_limits<double>::infinity();
    if (s == "-inf") return -std::numeric_limits<double>::infinity();
  }
  throw std::runtime_error(std::string("run log: key '") + key + "' is not a number");
}

double NumAt(const json& j, const char* key) { return ToNum(At(j, key), key); }

// An integer of type T, checked against T's range.
template <class T>
T IntegerOf(const json& v, const char* key) {
  return static_cast<T>(IntegerFromJson(v, key, std::numeric_limits<T>::min(), std::numeric_limits<T>::max()));
}

template <class T>
T Get(const json& j, const char* key) {
  if constexpr (std::is_integral_v<T> && !std::is_same_v<T, bool>) {
    return IntegerOf<T>(At(j, key), key);
  } else {
    try {
      return At(j, key).get<T>();
    } catch (const json::exception&) {
      throw std::runtime_error(std::string("run log: key '") + key + "' has the wrong type");
    }
  }
}

// A list of integers of type T, each checked against T's range.
template <class T>
std::vector<T> GetIntegers(const json& j, const char* key) {
  const json& list = At(j, key);
  if (!list.is_array()) throw std::runtime_error(std::string("run log: key '") + key + "' is not a list of integers");
  std::vector<T> out;
  for (const json& v : list) out.push_back(IntegerOf<T>(v, key));
  return out;
}

json PoseJson(const models::Pose2& p) { return json::array({Num(p.x_m), Num(p.y_m), Num(p.yaw_rad)}); }

models::Pose2 PoseFrom(const json& j, const char* key) {
  if (!j.is_array() || j.size() != 3)
    throw std::runtime_error(std::string("run log: key '") + key + "' is not [x, y, yaw]");
  return {ToNum(j[0], key), ToNum(j[1], key), ToNum(j[2], key)};
}

json Vec2Json(const models::Vec2& v) { return json::array({Num(v.x()), Num(v.y())}); }

models::Vec2 Vec2From(const json& j, const char* key) {
  if (!j.is_array() || j.size() != 2) throw std::runtime_error(std::string("run log: key '") + key + "' is not [x, y]");
  return {ToNum(j[0], key), ToNum(j[1], key)};
}

json FootprintJson(const models::Footprint& f) {
  json parts = json::array();
  for (const models::ConvexPolygon& part : f.parts()) {
    json vertices = json::array();
    for (const models::Vec2& v : part.vertices()) vertices.push_back(Vec2Json(v));
    parts.push_back(vertices);
  }
  return parts;
}

models::Footprint FootprintFrom(const json& j) {
  if (!j.is_array() || j.size() > static_cast<std::size_t>(models::kMaxFootprintParts)) {
    throw std::runtime_error("run log: key 'footprint_B' is not a list of at most " +
                             std::to_string(models::kMaxFootprintParts) + " parts");
  }
  models::Footprint f;
  for (const json& part : j) {
    if (!part.is_array() || part.size() > static_cast<std::size_t>(models::kMaxPolygonVertices)) {
      throw std::runtime_error("run log: a part of 'footprint_B' is not a list of at most " +
                               std::to_string(models::kMaxPolygonVertices) + " vertices");
    }
    std::vector<models::Vec2> vertices;
    for (const json& v : part) vertices.push_back(Vec2From(v, "footprint_B"));
    f.AddPart(models::ConvexPolygon::FromVertices(vertices));
  }
  return f;
}

json ObjectJson(const models::ObjectModel& m) {
  return {{"class", static_cast<int>(m.shape_class)},
          {"footprint_B", FootprintJson(m.footprint_B)},
          {"height_m", Num(m.height_m)},
          {"symmetry_order", m.symmetry_order},
          {"bounding_radius_m", Num(m.bounding_radius_m)},
          {"resting_on", m.resting_on},
          {"tilted", m.tilted}};
}

models::ObjectModel ObjectFrom(const json& j) {
  models::ObjectModel m;
  const int c = Get<int>(j, "class");
  if (c < 0 || c > static_cast<int>(models::ShapeClass::kUnknown))
    throw std::runtime_error("run log: key 'class' is out of range");
  m.shape_class = static_cast<models::ShapeClass>(c);
  m.footprint_B = FootprintFrom(At(j, "footprint_B"));
  m.height_m = NumAt(j, "height_m");
  m.symmetry_order = Get<int>(j, "symmetry_order");
  m.bounding_radius_m = NumAt(j, "bounding_radius_m");
  m.resting_on = Get<int>(j, "resting_on");
  m.tilted = Get<bool>(j, "tilted");
  return m;
}

json PushJson(const models::Push& p) {
  return {{"start_W", Vec2Json(p.start_W)},
          {"direction_rad", Num(p.direction_rad)},
          {"length_m", Num(p.length_m)},
          {"height_m", Num(p.height_m)}};
}

models::Push PushFrom(const json& j) {
  models::Push p;
  p.start_W = Vec2From(At(j, "start_W"), "start_W");
  p.direction_rad = NumAt(j, "direction_rad");
  p.length_m = NumAt(j, "length_m");
  p.height_m = NumAt(j, "height_m");
  return p;
}

json GraspJson(const models::Grasp& g) {
  return {{"pose_W", PoseJson(g.pose_W)}, {"score", Num(g.score)},         {"clearance_m", Num(g.clearance_m)},
          {"width_m", Num(g.width_m)},    {"opening_m", Num(g.opening_m)}, {"pads_flat", g.pads_flat}};
}

models::Grasp GraspFrom(const json& j) {
  models::Grasp g;
  g.pose_W = PoseFrom(At(j, "pose_W"), "pose_W");
  g.score = NumAt(j, "score");
  g.clearance_m = NumAt(j, "clearance_m");
  g.width_m = NumAt(j, "width_m");
  g.opening_m = NumAt(j, "opening_m");
  g.pads_flat = Get<bool>(j, "pads_flat");
  return g;
}

// At most `max` pushes from a list.
template <std::size_t N>
int PushesFrom(const json& j, const char* key, std::array<models::Push, N>* out) {
  const json& list = At(j, key);
  if (!list.is_array() || list.size() > N) {
    throw std::runtime_error(std::string("run log: key '") + key + "' is not a list of at most " + std::to_string(N) +
                             " pushes");
  }
  for (std::size_t i = 0; i < list.size(); ++i) (*out)[i] = PushFrom(list[i]);
  return static_cast<int>(list.size());
}

}  // namespace

std::int64_t IntegerFromJson(const json& j, const char* key, std::int64_t min, std::int64_t max) {
  // Only JSON integers, read as the type nlohmann stored them in (no conversion can overflow).
  bool exact = false;
  std::int64_t value = 0;
  if (j.is_number_unsigned()) {
    const std::uint64_t u = j.get<std::uint64_t>();
    exact = u <= static_cast<std::uint64_t>(std::numeric_limits<std::int64_t>::max());
    value = exact ? static_cast<std::int64_t>(u) : 0;
  } else if (j.is_number_integer()) {
    exact = true;
    value = j.get<std::int64_t>();
  }
  if (!exact || value < min || value > max) {
    throw std::runtime_error(std::string("run log: key '") + key + "' is not an integer in " + std::to_string(min) +
                             ".." + std::to_string(max));
  }
  return value;
}

json ObservationJson(const Observation& o) {
  json objects = json::array(), poses = json::array(), flags = json::array();
  for (const models::ObjectModel& m : o.world.scene.objects) objects.push_back(ObjectJson(m));
  for (int i = 0; i < o.world.state.num_objects; ++i) {
    poses.push_back(PoseJson(o.world.state.pose(i)));
    flags.push_back(o.world.state.flags[static_cast<std::size_t>(i)]);
  }
  const models::Workspace& w = o.world.scene.workspace;
  return {{"capture_ns", o.capture_ns},
          {"target_found", o.target_found},
          {"target_held", o.target_held},
          {"problem", o.problem},
          {"object_ids", o.object_ids},
          {"target", o.world.scene.target},
          {"workspace", json::array({Num(w.x_min_m), Num(w.x_max_m), Num(w.y_min_m), Num(w.y_max_m)})},
          {"objects", objects},
          {"poses_W", poses},
          {"flags", flags}};
}

Observation ObservationFromJson(const json& j) {
  Observation o;
  o.capture_ns = Get<std::int64_t>(j, "capture_ns");
  o.target_found = Get<bool>(j, "target_found");
  o.target_held = Get<bool>(j, "target_held");
  o.problem = Get<std::string>(j, "problem");
  o.object_ids = GetIntegers<int>(j, "object_ids");
  o.world.scene.target = Get<int>(j, "target");
  const json& w = At(j, "workspace");
  if (!w.is_array() || w.size() != 4)
    throw std::runtime_error("run log: key 'workspace' is not [x_min, x_max, y_min, y_max]");
  o.world.scene.workspace = {ToNum(w[0], "workspace"), ToNum(w[1], "workspace"), ToNum(w[2], "workspace"),
                             ToNum(w[3], "workspace")};
  for (const json& m : At(j, "objects")) o.world.scene.objects.push_back(ObjectFrom(m));
  const json& poses = At(j, "poses_W");
  const json& flags = At(j, "flags");
  if (!poses.is_array() || poses.size() > static_cast<std::size_t>(models::kMaxObjects) || !flags.is_array() ||
      flags.size() != poses.size()) {
    throw std::runtime_error("run log: keys 'poses_W' and 'flags' are not lists of one entry per object");
  }
  o.world.state.num_objects = static_cast<int>(poses.size());
  for (std::size_t i = 0; i < poses.size(); ++i) {
    o.world.state.poses[i] = PoseFrom(poses[i], "poses_W");
    o.world.state.flags[i] = IntegerOf<std::uint8_t>(flags[i], "flags");
  }
  return o;
}

json PlanJson(const anytime_mcts::Plan& p) {
  json pushes = json::array(), alternatives = json::array();
  for (int i = 0; i < p.num_pushes; ++i) pushes.push_back(PushJson(p.pushes[static_cast<std::size_t>(i)]));
  for (int i = 0; i < p.num_alternatives; ++i)
    alternatives.push_back(PushJson(p.alternatives[static_cast<std::size_t>(i)]));
  const anytime_mcts::PlanStats& s = p.stats;
  const std::vector<std::int64_t> per_thread(
      s.per_thread_iterations.begin(),
      s.per_thread_iterations.begin() + std::max(0, std::min(s.threads, anytime_mcts::kMaxThreads)));
  return {{"kind", p.kind == anytime_mcts::Plan::Kind::kPush ? "push" : "grasp"},
          {"grasp", GraspJson(p.grasp)},
          {"pushes", pushes},
          {"alternatives", alternatives},
          {"expected_value", Num(p.expected_value)},
          {"has_fallback", p.has_fallback},
          {"fallback_push", PushJson(p.fallback_push)},
          {"stats",
           {{"iterations", s.iterations},
            {"model_calls", s.model_calls},
            {"nodes", s.nodes},
            {"depth_reached", s.depth_reached},
            {"threads", s.threads},
            {"per_thread_iterations", per_thread},
            {"node_cap_reached", s.node_cap_reached},
            {"used_fallback", s.used_fallback}}}};
}

anytime_mcts::Plan PlanFromJson(const json& j) {
  anytime_mcts::Plan p;
  const std::string kind = Get<std::string>(j, "kind");
  if (kind != "push" && kind != "grasp")
    throw std::runtime_error("run log: key 'kind' is '" + kind + "', expected push or grasp");
  p.kind = kind == "push" ? anytime_mcts::Plan::Kind::kPush : anytime_mcts::Plan::Kind::kGraspNow;
  p.grasp = GraspFrom(At(j, "grasp"));
  p.num_pushes = PushesFrom(j, "pushes", &p.pushes);
  p.num_alternatives = PushesFrom(j, "alternatives", &p.alternatives);
  p.expected_value = NumAt(j, "expected_value");
  p.has_fallback = Get<bool>(j, "has_fallback");
  p.fallback_push = PushFrom(At(j, "fallback_push"));
  const json& s = At(j, "stats");
  p.stats.iterations = Get<std::int64_t>(s, "iterations");
  p.stats.model_calls = Get<std::int64_t>(s, "model_calls");
  p.stats.nodes = Get<std::int64_t>(s, "nodes");
  p.stats.depth_reached = Get<int>(s, "depth_reached");
  p.stats.threads = Get<int>(s, "threads");
  const auto per_thread = GetIntegers<std::int64_t>(s, "per_thread_iterations");
  if (per_thread.size() > p.stats.per_thread_iterations.size())
    throw std::runtime_error("run log: key 'per_thread_iterations' is too long");
  std::copy(per_thread.begin(), per_thread.end(), p.stats.per_thread_iterations.begin());
  p.stats.node_cap_reached = Get<bool>(s, "node_cap_reached");
  p.stats.used_fallback = Get<bool>(s, "used_fallback");
  return p;
}

json CanFrameJson(const drivers::CanFrame& f) {
  static constexpr char kHex[] = "0123456789abcdef";
  std::string data;
  for (int i = 0; i < f.dlc && i < 8; ++i) {
    data += kHex[f.data[static_cast<std::size_t>(i)] >> 4];
    data += kHex[f.data[static_cast<std::size_t>(i)] & 15];
  }
  return {{"id", f.id},   {"ext", f.extended}, {"rtr", f.remote},       {"err", f.error},
          {"dlc", f.dlc}, {"data", data},      {"t_ns", f.timestamp_ns}};
}

drivers::CanFrame CanFrameFromJson(const json& j) {
  drivers::CanFrame f;
  f.id = Get<std::uint32_t>(j, "id");
  f.extended = Get<bool>(j, "ext");
  f.remote = Get<bool>(j, "rtr");
  f.error = Get<bool>(j, "err");
  const int dlc = Get<int>(j, "dlc");
  const std::string data = Get<std::string>(j, "data");
  if (dlc < 0 || dlc > 8 || data.size() != 2 * static_cast<std::size_t>(dlc)) {
    throw std::runtime_error("run log: a CAN frame's 'dlc' " + std::to_string(dlc) + " does not match its data '" +
                             data + "'");
  }
  f.dlc = static_cast<std::uint8_t>(dlc);
  for (int i = 0; i < dlc; ++i) {
    const std::string byte = data.substr(2 * static_cast<std::size_t>(i), 2);
    if (byte.find_first_not_of("0123456789abcdefABCDEF") != std::string::npos) {
      throw std::runtime_error("run log: a CAN frame's data '" + data + "' is not hex");
    }
    f.data[static_cast<std::size_t>(i)] = static_cast<std::uint8_t>(std::stoi(byte, nullptr, 16));
  }
  f.timestamp_ns = Get<std::int64_t>(j, "t_ns");
  return f;
}

}  // namespace foresight::rt
