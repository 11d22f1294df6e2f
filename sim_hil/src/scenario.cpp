#include "foresight/sim_hil/scenario.hpp"

#include "scene_overlap.hpp"

#include <algorithm>
#include <array>
#include <cctype>
#include <charconv>
#include <cmath>
#include <fstream>
#include <iomanip>
#include <optional>
#include <sstream>

namespace foresight::sim_hil {
namespace {

constexpr std::array<std::string_view, 10> kFieldNames = {"shape", "r", "g",    "b",     "x",
                                                          "y",     "z", "roll", "pitch", "yaw"};
constexpr double kMaxZ_m = 0.5;
constexpr double kTargetColourTolerance = 0.02;
// Two bodies may interpenetrate by at most this much; more cannot be a real scene (e.g. a line
// written twice). Not 1 mm: 22 of the 100 published PMBS scenes place a block 1.5 mm inside the
// concave block's flat side (concave.obj is 45.1 mm across there), and they must load.
constexpr double kMaxOverlap_m = 0.002;

std::string Where(std::string_view source, int line, int field) {
  std::ostringstream s;
  s << source << ": line " << line << ", field " << field + 1 << " (" << kFieldNames[static_cast<std::size_t>(field)]
    << "): ";
  return s.str();
}

std::string KnownShapes() {
  std::string names;
  for (const models::ShapeDef& s : models::BuiltinShapes()) {
    if (!names.empty()) names += ", ";
    names += s.file_name;
  }
  return names;
}

double ParseNumber(std::string_view token, std::string_view source, int line, int field) {
  double value = 0.0;
  const char* end = token.data() + token.size();
  const auto [ptr, ec] = std::from_chars(token.data(), end, value);
  if (ec != std::errc() || ptr != end) {
    throw ScenarioError(Where(source, line, field) + "'" + std::string(token) + "' is not a number");
  }
  if (!std::isfinite(value)) {
    throw ScenarioError(Where(source, line, field) + "'" + std::string(token) + "' is not a finite number");
  }
  return value;
}

std::string Fixed(double v) {
  std::ostringstream s;
  s << v;
  return s.str();
}

SceneObject ParseLine(std::string_view text, std::string_view source, int line, const models::Workspace& ws) {
  // Split on white space.
  std::array<std::string_view, 11> tokens{};
  std::size_t count = 0, i = 0;
  while (i < text.size()) {
    while (i < text.size() && std::isspace(static_cast<unsigned char>(text[i]))) ++i;
    const std::size_t start = i;
    while (i < text.size() && !std::isspace(static_cast<unsigned char>(text[i]))) ++i;
    if (i > start) {
      if (count < tokens.size()) tokens[count] = text.substr(start, i - start);
      ++count;
    }
  }
  if (count != kFieldNames.size()) {
    throw ScenarioError(std::string(source) + ": line " + std::to_string(line) + ": expected 10 fields " +
                        "(<shape> r g b x y z roll pitch yaw), found " + std::to_string(count));
  }

  SceneObject obj;
  obj.line = line;
  const std::optional<models::ShapeClass> shape = models::ShapeClassFromFileName(tokens[0]);
  if (!shape) {
    throw ScenarioError(Where(source, line, 0) + "unknown shape '" + std::string(tokens[0]) + "' (expected one of " +
                        KnownShapes() + ")");
  }
  obj.shape = *shape;
  std::array<double, 9> v{};
  for (int f = 1; f < 10; ++f)
    v[static_cast<std::size_t>(f - 1)] = ParseNumber(tokens[static_cast<std::size_t>(f)], source, line, f);
  for (int c = 0; c < 3; ++c) {
    if (v[static_cast<std::size_t>(c)] < 0.0 || v[static_cast<std::size_t>(c)] > 1.0) {
      throw ScenarioError(Where(source, line, c + 1) + "colour " + Fixed(v[static_cast<std::size_t>(c)]) +
                          " is outside [0, 1]");
    }
  }
  obj.rgb = {v[0], v[1], v[2]};
  obj.p_W = {v[3], v[4], v[5]};
  obj.rpy_rad = {v[6], v[7], v[8]};
  if (obj.p_W.x() < ws.x_min_m || obj.p_W.x() > ws.x_max_m) {
    throw ScenarioError(Where(source, line, 4) + "x = " + Fixed(obj.p_W.x()) + " m is outside the workspace [" +
                        Fixed(ws.x_min_m) + ", " + Fixed(ws.x_max_m) + "]");
  }
  if (obj.p_W.y() < ws.y_min_m || obj.p_W.y() > ws.y_max_m) {
    throw ScenarioError(Where(source, line, 5) + "y = " + Fixed(obj.p_W.y()) + " m is outside the workspace [" +
                        Fixed(ws.y_min_m) + ", " + Fixed(ws.y_max_m) + "]");
  }
  if (obj.p_W.z() < 0.0 || obj.p_W.z() > kMaxZ_m) {
    throw ScenarioError(Where(source, line, 6) + "z = " + Fixed(obj.p_W.z()) + " m is outside [0, " + Fixed(kMaxZ_m) +
                        "]");
  }
  return obj;
}

// Refuses a scene in which two objects overlap by more than kMaxOverlap_m, naming both lines.
void RefuseOverlaps(const Scenario& scenario) {
  const std::size_t n = scenario.objects.size();
  for (std::size_t i = 0; i < n; ++i) {
    for (std::size_t j = i + 1; j < n; ++j) {
      const double depth_m = InterpenetrationDepth_m(scenario.objects[i], scenario.objects[j]);
      if (depth_m <= kMaxOverlap_m) continue;
      std::ostringstream what;
      what << scenario.source << ": lines " << scenario.objects[i].line << " and " << scenario.objects[j].line
           << ": the objects overlap by " << std::fixed << std::setprecision(1) << 1e3 * depth_m << " mm (at most "
           << 1e3 * kMaxOverlap_m << " mm is accepted): no real scene holds them";
      throw ScenarioError(what.str());
    }
  }
}

}  // namespace

Scenario ParseScenario(std::string_view text, std::string_view source, const models::Workspace& workspace) {
  Scenario scenario;
  scenario.source = std::string(source);
  int line = 0;
  std::size_t pos = 0;
  while (pos < text.size()) {
    std::size_t end = text.find('\n', pos);
    if (end == std::string_view::npos) end = text.size();
    std::string_view row = text.substr(pos, end - pos);
    pos = end + 1;
    ++line;
    const std::size_t first = row.find_first_not_of(" \t\r");
    if (first == std::string_view::npos || row[first] == '#') continue;
    scenario.objects.push_back(ParseLine(row, source, line, workspace));
  }
  if (scenario.objects.empty()) {
    throw ScenarioError(std::string(source) + ": empty scene (no objects; line 1 must be the blue target)");
  }
  const SceneObject& target = scenario.objects.front();
  if ((target.rgb - kTargetRgb).cwiseAbs().maxCoeff() > kTargetColourTolerance) {
    throw ScenarioError(std::string(source) + ": line " + std::to_string(target.line) +
                        ": no blue target: the first object must have the target colour " +
                        "RGB (78, 121, 167) / 255 = (0.306, 0.475, 0.655), found (" + Fixed(target.rgb.x()) + ", " +
                        Fixed(target.rgb.y()) + ", " + Fixed(target.rgb.z()) + ")");
  }
  RefuseOverlaps(scenario);
  return scenario;
}

Scenario LoadScenario(const std::filesystem::path& path, const models::Workspace& workspace) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw ScenarioError(path.string() + ": cannot open scene file");
  std::ostringstream content;
  content << in.rdbuf();
  return ParseScenario(content.str(), path.string(), workspace);
}

std::string FormatScenario(const Scenario& scenario) {
  std::ostringstream out;
  out.precision(17);
  for (const SceneObject& o : scenario.objects) {
    out << models::GetShape(o.shape).file_name;
    for (double v : {o.rgb.x(), o.rgb.y(), o.rgb.z(), o.p_W.x(), o.p_W.y(), o.p_W.z(), o.rpy_rad.x(), o.rpy_rad.y(),
                     o.rpy_rad.z()}) {
      out << ' ' << v;
    }
    out << '\n';
  }
  return out.str();
}

}  // namespace foresight::sim_hil
