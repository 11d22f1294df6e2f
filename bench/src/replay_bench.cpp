#include "foresight/bench/replay_bench.hpp"

#include "foresight/bench/sim_robot.hpp"
#include "foresight/drivers/device_config.hpp"
#include "foresight/models/data_files.hpp"
#include "foresight/rt/robot_config.hpp"
#include "foresight/rt/run_recorder.hpp"
#include "foresight/sim_hil/suites.hpp"

#include <chrono>
#include <cstdio>
#include <fstream>
#include <sstream>
#include <stdexcept>

namespace foresight::bench {
namespace {

std::string FileText(const std::filesystem::path& path) {
  std::ifstream in(path, std::ios::binary);
  std::ostringstream text;
  text << in.rdbuf();
  return text.str();
}

}  // namespace

RecordedRun RecordControllerEpisode(const sim_hil::Scenario& scenario, int trial, const EpisodeConfig& config,
                                    const std::optional<sim_hil::CameraConfig>& camera,
                                    const std::filesystem::path& path) {
  sim_hil::ReferenceWorld world(scenario, TrialWorldConfig(config, trial),
                                sim_hil::Perturbation{static_cast<std::uint64_t>(trial)});
  const std::unique_ptr<anytime_mcts::PushPlanner> planner =
      MakeEpisodePlanner(config, static_cast<std::uint64_t>(trial));
  std::optional<rt::CameraObserverConfig> seeing;
  if (camera) seeing = rt::CameraObserverSettings(rt::CameraSourceConfig{}, config.collision_margin_m);
  SimulatedCell cell(world, EpisodeControllerConfig(config), *planner, static_cast<std::uint64_t>(trial) + 1, seeing,
                     camera.value_or(sim_hil::CameraConfig{}));
  RecordedRun r;
  r.path = path;
  rt::RunRecorder recorder(path);
  recorder.WriteMetadata(
      "foresight", {{"clock_start_ns", std::to_string(cell.controller().clock().Now().time_since_epoch().count())},
                    {"lockstep", "1"},
                    {"scenario", scenario.source},
                    {"trial", std::to_string(trial)}});
  recorder.WriteMetadata("config", {{"drives.yaml", FileText(models::DataConfigFile("drives.yaml"))}});
  cell.controller().SetRunSink(&recorder);
  r.mission = cell.controller().Run().mission;
  cell.controller().SetRunSink(nullptr);
  recorder.Finish({{"reason", r.mission.reason}, {"actions", r.mission.actions}});
  r.can_entries_dropped = recorder.can_entries_dropped();
  return r;
}

nlohmann::json RunReplayBench(const ReplayBenchOptions& o) {
  if (!o.episode.iteration_budget)
    throw std::invalid_argument("bench replay: an iteration budget is required (bit-identical plans)");
  std::optional<sim_hil::CameraConfig> camera;
  if (o.perception) {
    camera.emplace();
    camera->noise.enabled = true;
    camera->noise.seed = static_cast<std::uint64_t>(o.trial);
  }
  std::filesystem::create_directories(o.scratch);
  nlohmann::json scenes = nlohmann::json::array();
  int identical = 0, runs = 0;
  for (const std::filesystem::path& file : sim_hil::SuiteFiles(o.suite)) {
    const sim_hil::Scenario scenario = sim_hil::LoadScenario(file);
    const std::string name = file.stem().string();
    const std::filesystem::path log_path = o.scratch / (name + ".mcap");
    const auto t0 = std::chrono::steady_clock::now();
    const RecordedRun rec = RecordControllerEpisode(scenario, o.trial, o.episode, camera, log_path);
    const auto t1 = std::chrono::steady_clock::now();
    const rt::RunLog log = rt::ReadRunLog(log_path);
    const std::unique_ptr<anytime_mcts::PushPlanner> planner =
        MakeEpisodePlanner(o.episode, static_cast<std::uint64_t>(o.trial));
    const rt::ReplayResult r = rt::Replay(log, EpisodeControllerConfig(o.episode), planner.get());
    const auto t2 = std::chrono::steady_clock::now();
    const bool same = r.identical() && rec.can_entries_dropped == 0 && !log.damage;
    nlohmann::json s = {{"scene", name},
                        {"identical", same},
                        {"outcome", rec.mission.reason},
                        {"actions", rec.mission.actions},
                        {"frames_checked", r.frames_checked},
                        {"plans_checked", r.plans_checked},
                        {"log_bytes", std::filesystem::file_size(log_path)},
                        {"record_s", std::chrono::duration<double>(t1 - t0).count()},
                        {"replay_s", std::chrono::duration<double>(t2 - t1).count()}};
    if (r.divergence) {
      s["difference"] = {{"t_ns", r.divergence->t_ns},
                         {"channel", r.divergence->channel},
                         {"recorded", r.divergence->expected},
                         {"replayed", r.divergence->actual}};
    }
    if (!r.stopped.empty()) s["stopped"] = r.stopped;
    std::printf("  %-10s %s  %6zu frames, %d plans, %s after %d action(s), %.1f MB\n", name.c_str(),
                same ? "identical" : "DIFFERS", r.frames_checked, static_cast<int>(r.plans_checked),
                rec.mission.reason.c_str(), rec.mission.actions,
                1e-6 * static_cast<double>(std::filesystem::file_size(log_path)));
    std::fflush(stdout);
    if (!o.keep) std::filesystem::remove(log_path);
    identical += same ? 1 : 0;
    ++runs;
    scenes.push_back(s);
  }
  return {{"suite", o.suite},
          {"trial", o.trial},
          {"iterations", *o.episode.iteration_budget},
          {"threads", o.episode.threads},
          {"observe", o.perception ? "perception" : "ground_truth"},
          {"runs", runs},
          {"identical", identical},
          {"scenes", scenes}};
}

}  // namespace foresight::bench
