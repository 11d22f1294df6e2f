// What the mission expected a push to do beside what the next observation showed: per object of
// the world the push was decided on, the planner's push model's pose after the push, the observed
// pose of the same object (matched by Observation::object_ids) and the error between them.
// Not real-time (it allocates); the mission thread's.
#pragma once

#include "foresight/models/push_model.hpp"
#include "foresight/rt/observer.hpp"

#include <vector>

namespace foresight::rt {

struct ObjectPrediction {
  int object_id = -1;            // its identity in the decision's observation (ObjectId)
  int symmetry_order = 1;        // of its footprint: the yaw error is taken modulo 2 pi / n
  models::Pose2 before_W;        // where it was when the push was decided
  models::Pose2 predicted_W;     // where the push model puts it after the push
  bool predicted_moved = false;  // the model moved it (PushOutcome::moved_mask)
  bool observed = false;         // the next observation holds it; else the fields below stay 0
  models::Pose2 observed_W;
  bool observed_moved = false;  // it moved from before_W (the model's "moved" thresholds)
  double error_m = 0.0;         // |observed - predicted| position in the table plane
  double error_rad = 0.0;       // |observed - predicted| yaw, modulo the symmetry

  // The objects the push is judged on: moved by the model, or in the world.
  bool Moved() const { return predicted_moved || observed_moved; }
};

struct PushPrediction {
  bool checked = false;                   // compared with a fresh observation after the push
  std::vector<ObjectPrediction> objects;  // by index of the decision's world
};

// The prediction of `push` from `seen`, the observation it was decided on; `model` must hold
// that observation's scene (PushModel::Reset).
PushPrediction PredictPush(const models::PushModel& model, const Observation& seen, const models::Push& push);

// Fills the observed side from `after`: each object found there by its identity (one that `after`
// lacks, or shows removed from the table, stays unobserved). `moved` gives the thresholds.
void CheckPrediction(const Observation& after, const models::PushModelConfig& moved, PushPrediction* prediction);

// Over the moved objects (ObjectPrediction::Moved) of a checked prediction.
struct PredictionSummary {
  int moved = 0, unobserved = 0;                    // moved ones, and those of them not observed
  double mean_error_m = 0.0, mean_error_rad = 0.0;  // over the observed moved ones
  int worst_id = -1;                                // the observed moved one with the largest error_m
  double worst_error_m = 0.0;
};
PredictionSummary SummarizePrediction(const PushPrediction& prediction);

}  // namespace foresight::rt
