// `foresight bench summarize`: the retrieval figures of a set of episode records, by the published
// definitions (docs/benchmark-protocol.md), with their standard errors and intervals, and the
// paired differences of planners run on the same trials.
#pragma once

#include <nlohmann/json.hpp>

#include <array>
#include <cstdint>
#include <optional>
#include <string>
#include <vector>

namespace foresight::bench {

// The fields of one episode record (a `bench retrieval` JSON line) that the figures use.
struct EpisodeRow {
  std::string suite, scene, planner, label, settings, observe;
  std::string through = "harness";  // "controller": through rt::Controller (records without the key: harness)
  int trial = 0;
  double collision_margin_mm = 0.0;
  double budget_ms = 0.0;
  int threads = 0;
  int actions = 0, grasp_attempts = 0, grasp_successes = 0;
  bool success = false;
  std::vector<double> decision_ms;
  // Through the controller only (absent from harness records).
  std::int64_t overruns = 0;
  int safety_refusals = 0, discarded_plans = 0;
  double cycle_compute_us_p99 = 0.0;
  // Through the controller, when a push was checked: the push model's error (mm), its mean and
  // 90th percentile over the episode's moved objects.
  std::optional<double> prediction_error_mm_mean, prediction_error_mm_p90;
};
// Reads a record; throws std::runtime_error naming `where` and the missing or mistyped key.
EpisodeRow EpisodeRowFromJson(const nlohmann::json& record, const std::string& where);

// Figures of one group of episodes (one suite at one margin, one planner configuration).
struct RetrievalFigures {
  int episodes = 0, successes = 0;
  double completion = 0.0;                  // successes / episodes
  std::array<double, 2> completion_ci95{};  // Wilson
  int grasp_attempts = 0, grasp_successes = 0;
  double grasp_success = 0.0;  // grasp successes / grasp attempts (0 without attempts)
  std::array<double, 2> grasp_success_ci95{};
  // VFT's figure: all episodes' actions / successful episodes (failed episodes cost); NaN when
  // no episode succeeded.
  double actions_mean = 0.0, actions_mean_se = 0.0;
  double actions_per_episode_mean = 0.0, actions_per_episode_se = 0.0;  // all episodes' actions / episodes
  double actions_per_success_mean = 0.0;  // successful episodes' actions / successful episodes
  int decisions = 0, decisions_over_budget_plus_5ms = 0;
  double decision_ms_p50 = 0.0, decision_ms_p99 = 0.0, decision_ms_max = 0.0;
  // Through the controller: sums over the episodes, and the largest per-episode p99 of the
  // cycle's own work (Read..Write, wall clock).
  bool through_controller = false;
  std::int64_t overruns = 0;
  int safety_refusals = 0, discarded_plans = 0;
  double cycle_compute_us_p99 = 0.0;
  // Over the episodes with a prediction error: how many, and the means of their per-episode mean
  // and 90th percentile (mm).
  int prediction_episodes = 0;
  double prediction_error_mm_mean = 0.0, prediction_error_mm_p90 = 0.0;
};
RetrievalFigures ComputeFigures(const std::vector<EpisodeRow>& episodes);

// Two planners on the same trials (matched by scene and trial): per-episode differences a - b.
struct PairedFigures {
  int pairs = 0;
  double actions_per_episode_diff = 0.0, actions_per_episode_diff_se = 0.0;
  double actions_per_episode_ratio = 0.0, actions_per_episode_ratio_se = 0.0;  // mean(a) / mean(b)
  double completion_diff = 0.0, completion_diff_se = 0.0;
};
PairedFigures ComparePaired(const std::vector<EpisodeRow>& a, const std::vector<EpisodeRow>& b);

// Groups the records by suite and collision margin ("vft-hard@1mm") and by planner (with its
// development-sweep settings in brackets, "mcts[robust_samples=1]", and "+perception" when
// observed through the camera), and returns
//   {"suites": {group: {planner: {<RetrievalFigures as snake_case keys>, label, role,
//                                  collision_margin_mm, budget_ms, threads, observe}}},
//    "paired": {group: {"mcts-greedy": {<PairedFigures>}, ...}},
//    "definitions": [[key, definition], ...]};
// *markdown receives the tables. Throws std::runtime_error when a group mixes budgets or thread
// counts, or holds one (scene, trial) twice (overlapping shards).
nlohmann::json Summarize(const std::vector<nlohmann::json>& records, std::string* markdown);

}  // namespace foresight::bench
