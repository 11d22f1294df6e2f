// `foresight bench perception`: accuracy and speed of the perception pipeline on rendered frames
// of the published scenes and of seeded random packed scenes, with and without depth noise.
// Also the adapter that feeds the reference world's camera frames to perception.
#pragma once

#include <cstdint>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "foresight/models/push_params.hpp"
#include "foresight/perception/rgbd_input.hpp"
#include "foresight/sim_hil/rgbd_camera.hpp"
#include "foresight/sim_hil/scenario.hpp"

namespace foresight::bench {

// A rendered frame as perception input: shallow (the images are shared, not copied).
perception::RgbdInput PerceptionInput(const sim_hil::RgbdFrame& frame);

// A random packed scene: n_objects upright blocks (6 .. 12 when 0: from the seed) of random
// shapes, yaws and palette colours around the workspace centre, each placed 0.5 .. 3 mm from a
// neighbour; the blue target first. Deterministic in `seed`.
sim_hil::Scenario RandomPackedScene(std::uint64_t seed, int n_objects = 0);

struct PerceptionBenchOptions {
  std::vector<std::string> suites = {"vft-simple", "vft-hard"};  // the published scenes
  int random_scenes = 100;
  // Dense flush packs (sim_hil/dense_generator.hpp): report seeds 10000 on, or development
  // seeds 0 on; rendered with depth noise.
  int dense_scenes = 50;
  bool dense_development = false;
  std::uint64_t seed = 1;
  int timing_repeats = 5;            // timed Perceive() calls per frame after the measured one
  bool compare_segmentation = true;  // also run every segmentation method (F1 per method)
  bool verbose = true;               // a line per scene
  // End-to-end cost: retrieval on this suite (at its default collision margin), each trial run twice (ground truth,
  // then perception on noisy frames) with the same start poses and planner seed. An iteration budget per decision keeps
  // the planner deterministic, so the difference is perception's alone. 0 trials skips it.
  std::string retrieval_suite = "vft-hard";
  int retrieval_trials = 3;
  std::int64_t retrieval_iterations = 400;
  int retrieval_threads = 2;
  models::PushParams params;  // the planner's model
  // The conditions to run, from kPerceptionConditions (empty: every one). The headline keys
  // come from "published"; a condition left out leaves its keys out of the report.
  std::vector<std::string> only;
};

inline const std::vector<std::string> kPerceptionConditions = {"published",   "tilt",  "jitter",  "depth",    "mesh",
                                                               "calibration", "dense", "unknown", "retrieval"};

// Runs the benchmark; returns the JSON report. Headline keys (published scenes with noise):
// detection_f1, detection_precision, detection_recall, pos_err_mm_median, pos_err_mm_p90,
// rot_err_deg_median, rot_err_deg_p90, shape_class_accuracy, target_accuracy,
// ms_per_frame_p50, ms_per_frame_p99, stage_ms_p50, stage_ms_p99; per condition under
// "conditions"; F1 per method under "segmentation_methods"; actions_delta_vs_ground_truth
// (perception minus ground truth in the retrieval summary's actions figure, all actions over
// successful episodes; null when skipped) and the detail under "retrieval", the per-episode
// paired difference with its standard error included.
nlohmann::json RunPerceptionBench(const PerceptionBenchOptions& options);

}  // namespace foresight::bench
