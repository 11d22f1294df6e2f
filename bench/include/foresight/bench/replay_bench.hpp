// `foresight bench replay`: every scene of a suite through the controller in lockstep with an
// iteration budget, recorded (rt/run_recorder.hpp), then replayed on the log alone
// (rt/run_replay.hpp): is each run reproduced bit for bit, every CAN frame sent and every plan?
#pragma once

#include "foresight/bench/retrieval.hpp"
#include "foresight/rt/run_replay.hpp"

#include <nlohmann/json.hpp>

#include <filesystem>
#include <optional>
#include <string>

namespace foresight::bench {

struct RecordedRun {
  std::filesystem::path path;  // the MCAP log
  rt::MissionResult mission;
  std::uint64_t can_entries_dropped = 0;
};

// One episode of `scenario` (trial `trial`) through the controller (EpisodeControllerConfig),
// recorded to `path`; with a camera configuration the controller sees rendered frames through
// its perception thread.
RecordedRun RecordControllerEpisode(const sim_hil::Scenario& scenario, int trial, const EpisodeConfig& config,
                                    const std::optional<sim_hil::CameraConfig>& camera,
                                    const std::filesystem::path& path);

struct ReplayBenchOptions {
  std::string suite = "vft-hard";
  int trial = 0;
  EpisodeConfig episode;          // its iteration_budget must be set
  bool perception = true;         // rendered frames through the perception thread, else the ground truth
  std::filesystem::path scratch;  // where the logs go (removed after each replay unless keep)
  bool keep = false;
};

// Per scene: identical or the first difference, frames and plans checked, log size; totals.
nlohmann::json RunReplayBench(const ReplayBenchOptions& options);

}  // namespace foresight::bench
