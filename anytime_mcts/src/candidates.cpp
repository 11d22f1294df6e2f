#include "foresight/anytime_mcts/candidates.hpp"

#include <cmath>

namespace foresight::anytime_mcts {
namespace {

using models::ConvexPolygon;
using models::Pose2;
using models::Vec2;

// True when the gripper footprint at `center` heading `dir_rad` stays `clearance` away from all
// objects on the table.
bool Clear(const models::PushModel& model, const models::PlanarState& state, const Vec2& center, double dir_rad,
           double clearance) {
  const ConvexPolygon pusher = model.PusherFootprint(center, dir_rad);
  const double reach0 = std::hypot(model.pusher().half_length_m, model.pusher().half_width_m) + clearance;
  for (int i = 0; i < state.num_objects; ++i) {
    if (state.flags[static_cast<std::size_t>(i)] & models::kRemoved) continue;
    const models::ObjectModel& o = model.scene().objects[static_cast<std::size_t>(i)];
    const double reach = reach0 + o.bounding_radius_m;
    if ((state.pose(i).Translation() - center).squaredNorm() > reach * reach) continue;
    for (const ConvexPolygon& part : o.footprint_B.parts()) {
      if (models::PolygonOverlap(pusher, part.Transformed(state.pose(i))).depth_m > -clearance) return false;
    }
  }
  return true;
}

// Backs the start off along -d from `first` until the gripper can descend; false if it never can.
bool BackOff(const models::PushModel& model, const models::PlanarState& state, const CandidateConfig& cfg,
             const Vec2& first, const Vec2& d, double dir_rad, Vec2* start) {
  for (double back = 0.0; back <= cfg.max_backoff_m; back += cfg.backoff_step_m) {
    const Vec2 p = first - back * d;
    if (!model.scene().workspace.Contains(p)) return false;
    if (Clear(model, state, p, dir_rad, cfg.clearance_m)) {
      *start = p;
      return true;
    }
  }
  return false;
}

void Emit(const CandidateConfig& cfg, const Vec2& start, double dir_rad, int object, int kind, CandidateList* out) {
  for (double len : cfg.lengths_m) {
    if (len <= 0.0 || out->size >= kMaxCandidates) continue;
    Candidate& c = out->items[static_cast<std::size_t>(out->size++)];
    c.push = {start, dir_rad, len, cfg.push_height_m};
    c.object = static_cast<std::int16_t>(object);
    c.kind = static_cast<std::int16_t>(kind);
  }
}

}  // namespace

void GenerateCandidates(const models::PushModel& model, const models::PlanarState& state, const CandidateConfig& cfg,
                        const models::Push* previous, CandidateList* out) {
  out->size = 0;
  const models::PlanarScene& scene = model.scene();
  const double lead = model.pusher().half_length_m + cfg.clearance_m;

  // The continuation: same direction, from where the previous push ended.
  if (previous != nullptr && scene.workspace.Contains(previous->End())) {
    Emit(cfg, previous->End(), previous->direction_rad, -1, 2, out);
  }
  const Vec2 target_xy = state.pose(scene.target).Translation();
  for (int i = 0; i < state.num_objects; ++i) {
    const auto k = static_cast<std::size_t>(i);
    const models::ObjectModel& o = scene.objects[k];
    if ((state.flags[k] & (models::kRemoved | models::kOutOfWorkspace)) || o.resting_on >= 0) continue;
    if (o.height_m <= cfg.push_height_m) continue;
    const Pose2& X = state.pose(i);
    if (cfg.target_only_pushes && (X.Translation() - target_xy).norm() > cfg.near_target_m) continue;
    const Vec2 center = X.Apply(model.body(i).cop_B);

    // Principal axes of the footprint (second moments of its vertices about the centre).
    double sxx = 0, syy = 0, sxy = 0;
    int count = 0;
    for (const ConvexPolygon& part : o.footprint_B.parts()) {
      for (const Vec2& v : part.vertices()) {
        const Vec2 r = X.Apply(v) - center;
        sxx += r.x() * r.x(), syy += r.y() * r.y(), sxy += r.x() * r.y(), ++count;
      }
    }
    const double axis = 0.5 * std::atan2(2.0 * sxy, sxx - syy);
    for (int a = 0; a < 4; ++a) {
      const double dir = axis + a * models::kPi / 2.0;
      const Vec2 d(std::cos(dir), std::sin(dir));
      // First start where the pusher's front face reaches the object's extent along -d.
      double extent = 0.0;
      for (const ConvexPolygon& part : o.footprint_B.parts()) extent = std::max(extent, part.Transformed(X).Support(-d) + center.dot(d));
      Vec2 start;
      if (BackOff(model, state, cfg, center - (extent + lead) * d, d, dir, &start)) Emit(cfg, start, dir, i, 0, out);
    }

    // Contour points, evenly spaced by arc length over the parts' outlines, aimed at the centre.
    double perimeter = 0.0;
    for (const ConvexPolygon& part : o.footprint_B.parts()) {
      for (int v = 0; v < part.size(); ++v) perimeter += (part[(v + 1) % part.size()] - part[v]).norm();
    }
    for (int c = 0; c < cfg.contour_points; ++c) {
      double target_len = perimeter * (c + 0.5) / cfg.contour_points;
      Vec2 point_B = Vec2::Zero();
      for (const ConvexPolygon& part : o.footprint_B.parts()) {
        for (int v = 0; v < part.size() && target_len >= 0.0; ++v) {
          const Vec2 e = part[(v + 1) % part.size()] - part[v];
          const double len = e.norm();
          if (target_len <= len) point_B = part[v] + e * (target_len / len);
          target_len -= len;
        }
      }
      const Vec2 p = X.Apply(point_B);
      const Vec2 to_center = center - p;
      if (to_center.norm() < 1e-4) continue;
      const Vec2 d = to_center.normalized();
      const double dir = std::atan2(d.y(), d.x());
      Vec2 start;
      if (BackOff(model, state, cfg, p - lead * d, d, dir, &start)) Emit(cfg, start, dir, i, 1, out);
    }
  }
}

}  // namespace foresight::anytime_mcts
