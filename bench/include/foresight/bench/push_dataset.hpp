// Pushes executed in the reference world, as data for calibrating and validating the push model:
// the settled start state (as the planar world the model sees), the push, and the outcome of an
// ensemble of Bullet runs whose start poses were perturbed (run 0 is unperturbed).
#pragma once

#include "foresight/models/push_model.hpp"
#include "foresight/sim_hil/reference_world.hpp"

#include <cstdint>
#include <functional>
#include <memory>
#include <vector>

namespace foresight::bench {

struct PushSample {
  std::shared_ptr<const models::PlanarWorld> before;  // shared by samples of the same state
  models::Push push;
  std::vector<models::PlanarState> runs;  // Bullet outcomes; runs[0] unperturbed
  std::vector<std::uint32_t> moved;       // per run: objects moved > 2 mm / 2 degrees
  sim_hil::WorldState after;              // the unperturbed run's final world state
  double bullet_ms = 0.0;                 // wall time of the unperturbed run
  int scene_objects = 0;
};

struct EnsembleConfig {
  int runs = 10;  // including the unperturbed one
  double position_sigma_m = 0.0003;
  double yaw_sigma_rad = 0.3 * models::kPi / 180.0;
};

// Runs `push` from the world's current state `start` (restored before each run).
PushSample RunPushEnsemble(sim_hil::ReferenceWorld& world, const sim_hil::WorldState& start,
                           std::shared_ptr<const models::PlanarWorld> before, const models::Push& push,
                           const EnsembleConfig& config, std::uint64_t seed);

// Reference outcome of one object over the ensemble: mean position, mean yaw (modulo the
// object's symmetry, around run 0's) and the spread (mean distance from the mean).
struct EnsembleStats {
  models::Vec2 mean_xy = models::Vec2::Zero();
  double mean_yaw_rad = 0.0;
  double spread_pos_m = 0.0;
  double spread_rot_rad = 0.0;
  double moved_fraction = 0.0;  // runs in which it moved
};
EnsembleStats ObjectStats(const PushSample& sample, int object);

// Errors of a predicted state against the ensemble for one object.
struct ObjectError {
  double pos_m = 0.0;
  double rot_rad = 0.0;  // symmetry-aware
};
ObjectError PredictionError(const PushSample& sample, const models::PlanarState& predicted, int object);

}  // namespace foresight::bench
