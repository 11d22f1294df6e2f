#include "run_setup.hpp"

#include "commands.hpp"

#include "foresight/bench/retrieval.hpp"
#include "foresight/rt/realtime.hpp"

#include <fstream>
#include <sstream>

namespace foresight::apps {
namespace {

std::string ReadText(const std::filesystem::path& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw CommandError("cannot read " + path.string());
  std::ostringstream text;
  text << in.rdbuf();
  return text.str();
}

}  // namespace

RunPlanner PrepareRun(rt::RobotConfig* config, const RunOverrides& o) {
  if (o.budget_ms) config->budget_ms = *o.budget_ms;
  if (o.threads) config->threads = *o.threads;
  bench::EpisodeConfig episode;
  episode.planner = anytime_mcts::ParsePlannerKind(config->planner);
  episode.threads = config->threads;
  episode.grasp_threshold = config->grasp_threshold;
  episode.params = models::LoadPushParams(config->push_params_path);
  // With more than two CPUs the planner's workers keep off the cycle's (rt::PlannerCpus).
  episode.worker_cpus = rt::PlannerCpus(config->controller.realtime.cpu);
  RunPlanner p;
  p.kind = episode.planner;
  p.planner = bench::MakeEpisodePlanner(episode, static_cast<std::uint64_t>(o.trial));
  config->controller.mission.budget =
      anytime_mcts::DecisionBudget(p.kind, config->budget_ms, o.iterations, std::nullopt);
  config->controller.mission.push_params = episode.params;  // the planner's model predicts each push
  return p;
}

rt::McapMap ConfigFiles(const std::filesystem::path& robot_yaml, const rt::RobotConfig& config) {
  const std::filesystem::path base = std::filesystem::absolute(robot_yaml).parent_path();
  rt::McapMap files;
  files["robot.yaml"] = ReadText(robot_yaml);
  for (const std::filesystem::path& p : {config.devices_path, config.push_params_path}) {
    files[std::filesystem::absolute(p).lexically_relative(base).generic_string()] = ReadText(p);
  }
  return files;
}

rt::RobotConfig ConfigFromFiles(const rt::McapMap& files, const std::filesystem::path& scratch) {
  const auto robot = files.find("robot.yaml");
  if (robot == files.end()) throw CommandError("the run log's config has no robot.yaml");
  // Files named above robot.yaml's folder ("../x.yaml") need as many folders below scratch.
  int depth = 0;
  for (const auto& [name, text] : files) {
    int up = 0;
    for (const std::filesystem::path& part : std::filesystem::path(name)) {
      if (part == "..") ++up;
    }
    if (std::filesystem::path(name).is_absolute())
      throw CommandError("the run log names a configuration file by an absolute path: " + name);
    depth = std::max(depth, up);
  }
  std::filesystem::path base = scratch;
  for (int i = 0; i < depth; ++i) base /= "up";
  for (const auto& [name, text] : files) {
    const std::filesystem::path at = (base / name).lexically_normal();
    std::filesystem::create_directories(at.parent_path());
    std::ofstream(at, std::ios::binary) << text;
  }
  try {
    return rt::LoadRobotConfig(base / "robot.yaml");
  } catch (const rt::RobotConfigError& e) {
    throw CommandError(std::string("the run log's configuration: ") + e.what());
  }
}

}  // namespace foresight::apps
