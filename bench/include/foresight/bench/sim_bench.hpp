// `foresight bench sim`: the reference world's cost per push and its own reproducibility (the
// noise floor every model is scored against), over a suite of scenes.
#pragma once

#include <nlohmann/json.hpp>

#include <string>

namespace foresight::bench {

struct SimBenchOptions {
  std::string suite = "vft-hard";
  int pushes_per_scene = 4;
  int ensemble_runs = 10;
  double perturb_position_m = 0.0003;
  double perturb_yaw_deg = 0.3;
  double push_length_m = 0.074;
  bool verbose = true;  // print a line per scene
};

// Runs the benchmark; returns the JSON report (keys bullet_ms_per_push_median, *_p90,
// noise_floor_pos_mm_mean, noise_floor_rot_deg_mean, ...).
nlohmann::json RunSimBench(const SimBenchOptions& options);

}  // namespace foresight::bench
