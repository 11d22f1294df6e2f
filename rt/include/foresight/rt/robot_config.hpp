// The controller's configuration file (config/robot.yaml): which devices (a drives.yaml beside it),
// which CAN interface, the cycle thread's real-time settings, the mission's heights, speeds and
// placement, the tool box, the planner and its per-decision budget, the e-stop input. Every error
// names the file, the line and the key (RobotConfigError).
#pragma once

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

struct RobotConfig {
  ControllerConfig controller;           // devices included
  std::filesystem::path devices_path;    // the drives.yaml it was read from
  std::string can_interface = "can0";    // SocketCAN, on the robot
  std::string planner = "mcts";          // anytime_mcts::ParsePlannerKind
  double budget_ms = 200.0;
  int threads = 2;
  double grasp_threshold = 0.8;
  std::filesystem::path push_params_path;
};

// Paths in the file are relative to the file's folder.
RobotConfig LoadRobotConfig(const std::filesystem::path& path);
RobotConfig ParseRobotConfig(std::string_view yaml_text, std::string_view source_name, const std::filesystem::path& base_dir);

}  // namespace foresight::rt
