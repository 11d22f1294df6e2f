// Scene files of the published benchmark (docs/published-setup.md, scene files). One object
// per line:
//   <shape file>  r g b  x y z  roll pitch yaw
// colour in [0, 1], position in metres (world frame W), fixed-axis roll-pitch-yaw in radians
// (R = Rz(yaw) Ry(pitch) Rx(roll)). Line 1 is the target, which must be the blue one.
#pragma once

#include "foresight/models/shapes.hpp"
#include "foresight/models/workspace.hpp"

#include <Eigen/Core>

#include <array>
#include <filesystem>
#include <stdexcept>
#include <string>
#include <string_view>
#include <vector>

namespace foresight::sim_hil {

// The published target colour, RGB (78, 121, 167) / 255.
inline const Eigen::Vector3d kTargetRgb{78.0 / 255.0, 121.0 / 255.0, 167.0 / 255.0};
// The published scenes' other block colours, RGB 0 .. 255.
inline constexpr std::array<std::array<int, 3>, 9> kPublishedClutterRgb255 = {{{89, 161, 79},
                                                                               {242, 142, 43},
                                                                               {156, 117, 95},
                                                                               {237, 201, 72},
                                                                               {186, 176, 172},
                                                                               {255, 87, 89},
                                                                               {176, 122, 161},
                                                                               {118, 183, 178},
                                                                               {255, 157, 167}}};

struct SceneObject {
  models::ShapeClass shape = models::ShapeClass::kCube;
  Eigen::Vector3d rgb = Eigen::Vector3d::Zero();  // each channel in [0, 1]
  Eigen::Vector3d p_W = Eigen::Vector3d::Zero();  // position of the body origin, m
  Eigen::Vector3d rpy_rad = Eigen::Vector3d::Zero();
  int line = 0;  // 1-based line in the source file
};

struct Scenario {
  std::string source;                // file path or a name, used in messages
  std::vector<SceneObject> objects;  // objects[0] is the target
};

// Bad scene input. what() reads "<source>: line <l>, field <n> (<name>): <problem>" or
// "<source>: <problem>" for whole-file problems.
class ScenarioError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

// Parses a whole scene; throws ScenarioError on the first problem (nothing is half-loaded).
// Blank lines and lines starting with '#' are skipped. Positions must lie in `workspace`
// (x, y) and 0 <= z <= 0.5 m; two objects whose bodies (their shapes' prisms at their poses)
// interpenetrate by more than 2 mm are refused with both lines named.
Scenario ParseScenario(std::string_view text, std::string_view source, const models::Workspace& workspace = {});
// Reads and parses a file; an unreadable file is a ScenarioError too.
Scenario LoadScenario(const std::filesystem::path& path, const models::Workspace& workspace = {});

// Writes a scene in the same format (full double precision); Parse(Format(s)) == s.
std::string FormatScenario(const Scenario& scenario);

}  // namespace foresight::sim_hil
