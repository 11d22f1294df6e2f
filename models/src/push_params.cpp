#include "foresight/models/push_params.hpp"

#include <yaml-cpp/yaml.h>

#include <cmath>
#include <fstream>
#include <sstream>

namespace foresight::models {
namespace {

double Number(const YAML::Node& parent, const std::string& key, const std::string& where, const std::string& source,
              bool positive) {
  const std::string name = where.empty() ? key : where + "." + key;
  const YAML::Node node = parent[key];
  if (!node) throw ParamsError(source + ": " + name + ": missing");
  double v = 0.0;
  try {
    v = node.as<double>();
  } catch (const YAML::Exception&) {
    throw ParamsError(source + ": " + name + ": must be a number (got '" + YAML::Dump(node) + "')");
  }
  if (!std::isfinite(v) || (positive && v <= 0.0)) {
    std::ostringstream s;
    s << source << ": " << name << ": must be a " << (positive ? "positive" : "finite") << " number (got " << v << ")";
    throw ParamsError(s.str());
  }
  return v;
}

}  // namespace

PushParams DefaultPushParams() {
  PushParams p;
  for (const ShapeDef& s : BuiltinShapes()) {
    Vec2 lo(1e9, 1e9), hi(-1e9, -1e9);
    for (const ConvexPolygon& part : s.cross_section_B.parts()) {
      for (const Vec2& v : part.vertices()) lo = lo.cwiseMin(v), hi = hi.cwiseMax(v);
    }
    p.For(s.shape_class).torsion_radius_m = 0.5 * (hi - lo).norm();
  }
  return p;
}

PushParams ParsePushParams(const std::string& yaml_text, const std::string& source) {
  YAML::Node root;
  try {
    root = YAML::Load(yaml_text);
  } catch (const YAML::Exception& e) {
    throw ParamsError(source + ": not valid YAML: " + e.what());
  }
  if (!root.IsMap()) throw ParamsError(source + ": expected a mapping at the top level");
  PushParams p;
  const YAML::Node shapes = root["shapes"];
  if (!shapes || !shapes.IsMap())
    throw ParamsError(source + ": shapes: missing (a mapping from shape name to parameters)");
  for (const auto& entry : shapes) {
    if (!entry.first.IsScalar()) throw ParamsError(source + ": shapes: expected shape names as keys");
    const std::string name = entry.first.Scalar();
    const ShapeDef* def = nullptr;
    for (const ShapeDef& s : BuiltinShapes()) {
      if (s.name == name) def = &s;
    }
    if (def == nullptr) {
      std::string known;
      for (const ShapeDef& s : BuiltinShapes()) {
        if (!known.empty()) known += ", ";
        known += s.name;
      }
      throw ParamsError(source + ": shapes." + name + ": unknown shape (expected one of " + known + ")");
    }
  }
  for (const ShapeDef& s : BuiltinShapes()) {
    std::string where = "shapes.";
    where += s.name;
    const YAML::Node node = shapes[std::string(s.name)];
    const std::string at = source + ": " + where;
    if (!node) throw ParamsError(at + ": missing");
    if (!node.IsMap()) throw ParamsError(at + ": expected a mapping of the shape's parameters");
    ShapeFriction& f = p.For(s.shape_class);
    f.torsion_radius_m = Number(node, "torsion_radius_m", where, source, true);
    f.cop_offset_m = {Number(node, "cop_offset_x_m", where, source, false),
                      Number(node, "cop_offset_y_m", where, source, false)};
    f.friction_weight = Number(node, "friction_weight", where, source, true);
  }
  p.unknown_torsion_factor = Number(root, "unknown_torsion_factor", "", source, true);
  p.pusher_object_friction = Number(root, "pusher_object_friction", "", source, true);
  p.object_object_friction = Number(root, "object_object_friction", "", source, true);
  p.post_push_slide_m = Number(root, "post_push_slide_m", "", source, false);
  p.pusher_inflation_m = Number(root, "pusher_inflation_m", "", source, false);
  return p;
}

PushParams LoadPushParams(const std::filesystem::path& path) {
  std::ifstream in(path);
  if (!in) throw ParamsError(path.string() + ": cannot open parameter file");
  std::ostringstream text;
  text << in.rdbuf();
  return ParsePushParams(text.str(), path.string());
}

std::string FormatPushParams(const PushParams& p, const std::string& header_comment) {
  std::ostringstream out;
  out.precision(6);
  std::istringstream header(header_comment);
  for (std::string line; std::getline(header, line);) out << "# " << line << "\n";
  out << "shapes:\n";
  for (const ShapeDef& s : BuiltinShapes()) {
    const ShapeFriction& f = p.For(s.shape_class);
    out << "  " << s.name << ":\n"
        << "    torsion_radius_m: " << f.torsion_radius_m << "\n"
        << "    cop_offset_x_m: " << f.cop_offset_m.x() << "\n"
        << "    cop_offset_y_m: " << f.cop_offset_m.y() << "\n"
        << "    friction_weight: " << f.friction_weight << "\n";
  }
  out << "unknown_torsion_factor: " << p.unknown_torsion_factor << "\n"
      << "pusher_object_friction: " << p.pusher_object_friction << "\n"
      << "object_object_friction: " << p.object_object_friction << "\n"
      << "post_push_slide_m: " << p.post_push_slide_m << "\n"
      << "pusher_inflation_m: " << p.pusher_inflation_m << "\n";
  return out.str();
}

}  // namespace foresight::models
