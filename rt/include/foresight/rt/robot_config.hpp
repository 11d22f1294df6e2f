// The controller's configuration file (config/robot.yaml): which devices (a drives.yaml beside it),
// which CAN interface, the cycle thread's real-time settings, the mission's heights, speeds and
// placement, the tool box, the planner and its per-decision budget, the camera source, the e-stop
// input. Every error
// names the file, the line and the key (RobotConfigError).
#pragma once

#include "foresight/rt/camera_observer.hpp"
#include "foresight/rt/controller.hpp"

#include <cstdint>
#include <filesystem>
#include <optional>
#include <stdexcept>
#include <string>
#include <string_view>

namespace foresight::rt {

class RobotConfigError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

// Where the robot's frames come from (docs/camera-bridge.md).
struct CameraSourceConfig {
  enum class Kind : std::uint8_t { kShm, kReplay };
  Kind kind = Kind::kShm;
  std::string segment = "/foresight-camera";  // kShm: the bridge's shared-memory segment
  std::filesystem::path directory;            // kReplay: camera.json and <stem>_depth.png / _rgb.png
  double watchdog_ms = 2000.0;                // no fresh frame for this long: hold, report, look again
  double held_min_top_m = 0.12;               // the target seen this high after a lift is held
  // The camera self-check (perception/table_plane.hpp): frames whose table looks tilted or
  // shifted beyond these are reported degraded; `correct` projects them from the corrected pose.
  struct SelfCheck {
    bool correct = false;
    double warn_tilt_deg = 0.3;
    double warn_height_m = 0.003;
  } self_check;
};

struct RobotConfig {
  ControllerConfig controller;         // devices included
  std::filesystem::path devices_path;  // the drives.yaml it was read from
  std::string can_interface = "can0";  // SocketCAN, on the robot
  std::string planner = "mcts";        // anytime_mcts::ParsePlannerKind
  double budget_ms = 200.0;
  int threads = 2;
  double grasp_threshold = 0.8;
  std::filesystem::path push_params_path;
  CameraSourceConfig camera;
};

// The perception thread's settings from the camera section; perceived objects are planned
// `object_margin_m` larger on every side.
CameraObserverConfig CameraObserverSettings(const CameraSourceConfig& camera, double object_margin_m = 0.0);

// Paths in the file are relative to the file's folder.
RobotConfig LoadRobotConfig(const std::filesystem::path& path);
RobotConfig ParseRobotConfig(std::string_view yaml_text, std::string_view source_name,
                             const std::filesystem::path& base_dir);

}  // namespace foresight::rt
