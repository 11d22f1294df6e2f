// What `foresight run` and `foresight replay` set up alike: the robot configuration with the
// command line's overrides, the episode's planner and decision budget, and the configuration
// files as a run log carries them (so a replay reads exactly what the run read).
#pragma once

#include "foresight/anytime_mcts/planner_factory.hpp"
#include "foresight/rt/mcap.hpp"
#include "foresight/rt/robot_config.hpp"

#include <filesystem>
#include <memory>
#include <optional>

namespace foresight::apps {

struct RunOverrides {
  std::optional<double> budget_ms;
  std::optional<int> threads;
  std::optional<std::int64_t> iterations;
  int trial = 0;
};

struct RunPlanner {
  anytime_mcts::PlannerKind kind{};
  std::unique_ptr<anytime_mcts::PushPlanner> planner;
};

// Applies the overrides to `config` (budget, threads, the mission's decision budget and push
// model) and makes the planner as bench retrieval does (seed = trial).
RunPlanner PrepareRun(rt::RobotConfig* config, const RunOverrides& overrides);

// robot.yaml and the files it names, by their paths relative to robot.yaml's folder.
rt::McapMap ConfigFiles(const std::filesystem::path& robot_yaml, const rt::RobotConfig& config);
// Writes the files of ConfigFiles under `scratch` and reads robot.yaml back from there. Throws
// CommandError when a name would leave `scratch` or the configuration is bad.
rt::RobotConfig ConfigFromFiles(const rt::McapMap& files, const std::filesystem::path& scratch);

}  // namespace foresight::apps
