// Fits the push model's parameters to the reference world (`foresight calibrate`): single-object
// pushes of every shape (torsion radius, centre-of-pressure offset per class; pusher friction,
// pusher inflation and post-push slide globally) and pushes in generated packed scenes
// (object-object friction). Scenes here never overlap the validation set of `bench model`.
#pragma once

#include "foresight/bench/push_dataset.hpp"

#include <cstdint>
#include <string>
#include <vector>

namespace foresight::bench {

struct CalibrationOptions {
  int singles_per_shape = 40;
  int multi_scenes = 30;
  int pushes_per_multi_scene = 4;
  int ensemble_runs = 3;
  std::uint64_t seed = 1000;  // validation uses seeds below 1000
  int rounds = 2;
  bool verbose = true;
};

struct CalibrationData {
  std::vector<PushSample> single;  // one object on the table
  std::vector<PushSample> multi;   // packed scenes
};

CalibrationData CollectCalibrationData(const CalibrationOptions& options);

// Robust loss of the model over samples: Huber of position error / 2 mm plus rotation error / 2
// degrees, for every object that moved in Bullet or in the model.
double DatasetLoss(const std::vector<PushSample>& samples, const models::PushParams& params,
                   const models::PushModelConfig& config = {});

// Coordinate-block descent with Nelder-Mead per block, from `start`. Appends a line per block
// to *log.
models::PushParams FitPushParams(const CalibrationData& data, const models::PushParams& start,
                                 const CalibrationOptions& options, std::string* log);

}  // namespace foresight::bench
