#include "foresight/rt/prediction.hpp"

#include <cmath>

namespace foresight::rt {
namespace {

// The index of the object with identity `id` in `o`, or -1 (untracked, absent, or off the table).
int FindObject(const Observation& o, int id) {
  if (id < 0) return -1;
  for (int j = 0; j < o.world.state.num_objects; ++j) {
    const bool removed = (o.world.state.flags[static_cast<std::size_t>(j)] & models::kRemoved) != 0;
    if (ObjectId(o, j) == id) return removed ? -1 : j;
  }
  return -1;
}

bool Displaced(const models::Pose2& a, const models::Pose2& b, int symmetry_order, const models::PushModelConfig& c) {
  return (a.Translation() - b.Translation()).norm() > c.moved_distance_m ||
         models::SymmetricAngleDistance(a.yaw_rad, b.yaw_rad, symmetry_order) > c.moved_angle_rad;
}

}  // namespace

PushPrediction PredictPush(const models::PushModel& model, const Observation& seen, const models::Push& push) {
  models::PlanarState after;
  const models::PushOutcome outcome = model.Predict(seen.world.state, push, &after);
  PushPrediction p;
  for (int i = 0; i < seen.world.state.num_objects; ++i) {
    ObjectPrediction o;
    o.object_id = ObjectId(seen, i);
    o.symmetry_order = seen.world.scene.objects[static_cast<std::size_t>(i)].symmetry_order;
    o.before_W = seen.world.state.pose(i);
    o.predicted_W = after.pose(i);
    o.predicted_moved = (outcome.moved_mask & (1u << i)) != 0;
    p.objects.push_back(o);
  }
  return p;
}

void CheckPrediction(const Observation& after, const models::PushModelConfig& moved, PushPrediction* prediction) {
  prediction->checked = true;
  for (ObjectPrediction& o : prediction->objects) {
    const int j = FindObject(after, o.object_id);
    o.observed = j >= 0;
    if (!o.observed) continue;
    o.observed_W = after.world.state.pose(j);
    o.observed_moved = Displaced(o.observed_W, o.before_W, o.symmetry_order, moved);
    o.error_m = (o.observed_W.Translation() - o.predicted_W.Translation()).norm();
    o.error_rad = models::SymmetricAngleDistance(o.observed_W.yaw_rad, o.predicted_W.yaw_rad, o.symmetry_order);
  }
}

PredictionSummary SummarizePrediction(const PushPrediction& prediction) {
  PredictionSummary s;
  int observed = 0;
  for (const ObjectPrediction& o : prediction.objects) {
    if (!o.Moved()) continue;
    ++s.moved;
    if (!o.observed) {
      ++s.unobserved;
      continue;
    }
    ++observed;
    s.mean_error_m += o.error_m;
    s.mean_error_rad += o.error_rad;
    if (s.worst_id < 0 || o.error_m > s.worst_error_m) s.worst_id = o.object_id, s.worst_error_m = o.error_m;
  }
  if (observed > 0) s.mean_error_m /= observed, s.mean_error_rad /= observed;
  return s;
}

}  // namespace foresight::rt
