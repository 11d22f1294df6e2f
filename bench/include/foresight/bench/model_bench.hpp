// `foresight bench model`: validates the push model and the grasp evaluator against the reference
// world on (scene, push) pairs from the 32 published scenes and seeded generated packed scenes
// (seeds below 1000, disjoint from calibration), pushes drawn from the planner's candidates.
#pragma once

#include "foresight/models/push_params.hpp"

#include <nlohmann/json.hpp>

#include <cstdint>
#include <string>

namespace foresight::bench {

struct ModelBenchOptions {
  models::PushParams params;
  std::string params_source;  // shown in the report
  int published_pushes_per_scene = 16;
  int generated_scenes = 60;
  int generated_pushes_per_scene = 10;
  int ensemble_runs = 10;
  int ranking_states = 30;  // states whose every candidate runs in Bullet
  int grasp_yaws_per_state = 8;
  int timing_pushes_per_size = 150;
  int timing_repeats = 20;
  std::uint64_t seed = 1;
  int threads = 2;  // Bullet runs of different states in parallel; timing on one
  bool verbose = true;
};

// JSON keys: us_per_push_p50_10obj, speedup_vs_bullet, pos_err_mm_median_single,
// rot_err_deg_median_single, pos_err_mm_median_chain, rot_err_deg_median_chain, moved_f1,
// spearman_median, top1_agreement, grasp_precision, grasp_recall, and more.
nlohmann::json RunModelBench(const ModelBenchOptions& options);

}  // namespace foresight::bench
