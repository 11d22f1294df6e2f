#include "foresight/anytime_mcts/candidates.hpp"

#include <cmath>

namespace foresight::anytime_mcts {
namespace {

using models::ConvexPolygon;
using models::Pose2;
using models::Vec2;

// Every object's footprint parts in the world, once per call.
struct WorldParts {
  std::array<ConvexPolygon, models::kMaxObjects * models::kMaxFootprintParts> parts;
  std::array<int, models::kMaxObjects + 1> begin{};
  std::array<Vec2, models::kMaxObjects> center{};
  std::array<double, models::kMaxObjects> radius{};
  int num_objects = 0;
};

void FillWorldParts(const models::PushModel& model, const models::PlanarState& state, WorldParts* w) {
  int p = 0;
  w->num_objects = state.num_objects;
  for (int i = 0; i < state.num_objects; ++i) {
    const auto k = static_cast<std::size_t>(i);
    w->begin[k] = p;
    w->center[k] = state.pose(i).Translation();
    w->radius[k] = model.scene().objects[k].bounding_radius_m;
    if (state.flags[k] & models::kRemoved) continue;
    for (const ConvexPolygon& part : model.scene().objects[k].footprint_B.parts()) {
      w->parts[static_cast<std::size_t>(p++)] = part.Transformed(state.pose(i));
    }
  }
  w->begin[static_cast<std::size_t>(state.num_objects)] = p;
}

// Backs the start off along -d from `first` until the gripper footprint, grown by the clearance,
// overlaps no object: each round jumps past every overlapped object at once. False if the start
// would go further than max_backoff_m or leave the workspace.
bool BackOff(const models::PushModel& model, const WorldParts& world, const CandidateConfig& cfg, const Vec2& first,
             const Vec2& d, double dir_rad, Vec2* start) {
  const double half_l = model.pusher().half_length_m + model.params().pusher_inflation_m + cfg.clearance_m;
  const double half_w = model.pusher().half_width_m + model.params().pusher_inflation_m + cfg.clearance_m;
  const double reach0 = std::hypot(half_l, half_w);
  Vec2 p = first;
  for (int round = 0; round < 16; ++round) {
    const ConvexPolygon pusher = ConvexPolygon::Box(Vec2::Zero(), half_l, half_w).Transformed({p.x(), p.y(), dir_rad});
    double back = 0.0;
    for (int i = 0; i < world.num_objects; ++i) {
      const auto k = static_cast<std::size_t>(i);
      const double reach = reach0 + world.radius[k];
      if ((world.center[k] - p).squaredNorm() > reach * reach) continue;
      for (int q = world.begin[k]; q < world.begin[k + 1]; ++q) {
        double enter = 0.0, exit = 0.0;
        models::SweepOverlapInterval(pusher, -d, world.parts[static_cast<std::size_t>(q)], &enter, &exit);
        if (enter < 0.0 && exit > 0.0) back = std::max(back, exit);
      }
    }
    if (back == 0.0) {
      *start = p;
      return model.scene().workspace.Contains(p);
    }
    p -= (back + 1e-4) * d;
    if ((p - first).norm() > cfg.max_backoff_m || !model.scene().workspace.Contains(p)) return false;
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
  thread_local WorldParts world;
  FillWorldParts(model, state, &world);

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
      for (const ConvexPolygon& part : o.footprint_B.parts())
        extent = std::max(extent, part.Transformed(X).Support(-d) + center.dot(d));
      Vec2 start;
      if (BackOff(model, world, cfg, center - (extent + lead) * d, d, dir, &start)) Emit(cfg, start, dir, i, 0, out);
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
      if (BackOff(model, world, cfg, p - lead * d, d, dir, &start)) Emit(cfg, start, dir, i, 1, out);
    }
  }
}

}  // namespace foresight::anytime_mcts
