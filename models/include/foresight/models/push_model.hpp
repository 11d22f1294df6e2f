// A fast reduced-order model of a straight push by the closed gripper: quasi-static planar
// mechanics integrated over pusher travel. Table friction is an ellipsoidal limit surface per
// object (torsion radius and centre of pressure from PushParams); pusher-object and object-object
// contacts have Coulomb friction; chains form when pushed objects push others.
//
// Each step the pusher advances by step_m; contacts within a margin become constraints
// (no penetration, friction cone) on the planar displacements of the objects they reach (the
// island starts from the pusher's contacts and the objects that moved in the last step, and grows
// when the solution presses on a static neighbour), which minimise the limit-surface dissipation
// metric.
// A few Gauss-Seidel sweeps guess the active set; up to exact_max_rows rows it is then solved
// exactly by pivoting, beyond that by Gauss-Seidel. Each object's metric is reweighted by its
// previous speed so that chains share force the Coulomb way. Steps without pusher motion then
// relax what the final one left penetrating (a second and later one only while an overlap
// deeper than relax_tolerance_m is left).
//
// Constant after construction; Predict is const, allocation-free and safe to call from many
// threads at once (all scratch lives on the stack). The PlanarScene is copied in.
#pragma once

#include "foresight/models/push.hpp"
#include "foresight/models/push_params.hpp"
#include "foresight/models/world_state.hpp"

#include <cstdint>
#include <vector>

namespace foresight::models {

// The closed 2F-85 pads seen from above: 12.7 mm along the push, 22 mm across it.
struct PusherGeometry {
  double half_length_m = 0.00635;
  double half_width_m = 0.011;
  double height_m = 0.0375;  // pad height above the push height
};

struct PushModelConfig {
  double step_m = 0.010;              // pusher travel per step while in contact
  int guess_iterations = 4;           // Gauss-Seidel sweeps that guess the active set
  int exact_max_rows = 16;            // exact pivoting when the active set has at most this many rows
  int solver_iterations = 10;         // Gauss-Seidel fallback: at most, per solve
  double solver_tolerance = 1e-4;     // stop when impulses change by less than this share
  double contact_margin_m = 0.0005;   // speculative contacts closer than this (plus the step)
  double min_speed_ratio = 0.05;      // speed floor for the reweighting (static friction)
  int max_relax_steps = 4;            // steps without pusher motion after the push, at most
  double relax_tolerance_m = 0.0003;  // ... taken while an overlap deeper than this is left
  double moved_distance_m = 0.002;    // "moved" thresholds, as for the reference world
  double moved_angle_rad = 2.0 * kPi / 180.0;
};

// Cases the model knows it handles poorly; any set flag means "not confident".
enum PushFlag : std::uint16_t {
  kPushWedged = 1 << 0,        // contacts left penetrating: wedging or jamming
  kPushTipping = 1 << 1,       // the pusher hit an object high up: it may tip
  kPushTiltedMoved = 1 << 2,   // an object lying on its side (it may roll) moved
  kPushStackedMoved = 1 << 3,  // an object carrying another moved
  kPushIslandLimit = 1 << 4,   // more objects in contact than the solver takes at once
};

struct PushOutcome {
  std::uint32_t moved_mask = 0;  // bit i: object i displaced > 2 mm or rotated > 2 degrees
  std::uint32_t left_mask = 0;   // bit i: object i's centre left the workspace
  std::uint16_t flags = 0;       // PushFlag bits
  int steps = 0;                 // solver steps taken
  int max_island = 0;            // most objects moving together in one step
  bool confident() const { return flags == 0; }
};

inline constexpr int kMaxIsland = 16;

class PushModel {
 public:
  PushModel(const PlanarScene& scene, const PushParams& params, const PusherGeometry& pusher = {},
            const PushModelConfig& config = {});

  // Replaces the scene (configure time; allocates only when the scene is larger than any before).
  // Not safe while Predict runs on another thread.
  void Reset(const PlanarScene& scene);
  // Reserves room for scenes of up to `objects` objects with `vertices` footprint vertices.
  void Reserve(int objects, int vertices);

  // Predicts the state after `push`. `out` may alias `in`. Thread-safe, allocation-free.
  PushOutcome Predict(const PlanarState& in, const Push& push, PlanarState* out) const;

  const PlanarScene& scene() const { return scene_; }
  const PushParams& params() const { return params_; }
  const PusherGeometry& pusher() const { return pusher_; }
  const PushModelConfig& config() const { return config_; }
  // The pusher's footprint at a pose (centre, heading), in the world.
  ConvexPolygon PusherFootprint(const Vec2& center_W, double direction_rad) const;

  // Per-object friction model, fixed at construction.
  struct BodyModel {
    Vec2 cop_B = Vec2::Zero();  // centre of pressure, body frame
    double c2_m2 = 1e-3;        // torsion radius squared
    double inv_weight = 1.0;    // 1 / friction weight
    double radius_m = 0.0;      // footprint bounding radius about the body origin
  };
  const BodyModel& body(int i) const { return bodies_[static_cast<std::size_t>(i)]; }

 private:
  PlanarScene scene_;
  PushParams params_;
  PusherGeometry pusher_;
  PushModelConfig config_;
  std::vector<BodyModel> bodies_;
  // Every footprint part of every object in order, in the body frame.
  struct PartModel {
    int first = 0, count = 0;  // into vertices_B_ / normals_B_
    Vec2 center_B = Vec2::Zero();
    double radius_m = 0.0;
  };
  std::vector<PartModel> parts_B_;
  std::vector<Vec2> vertices_B_, normals_B_;
};

// Contact points of two convex polygons closer than `margin_m` (Box2D-style reference face and
// clipped incident edge): at most two, normal from a to b, separation < 0 when penetrating.
struct ContactPoint {
  Vec2 p_W = Vec2::Zero();
  Vec2 normal_ab = Vec2::UnitX();
  double separation_m = 0.0;
};
int CollidePolygons(const ConvexPolygon& a, const ConvexPolygon& b, double margin_m, ContactPoint out[2]);

// Distance `a` can travel along unit `dir` before touching `b` (0 when already touching,
// +infinity when it never will).
double SweepDistance(const ConvexPolygon& a, const Vec2& dir, const ConvexPolygon& b);
// The travel interval [*enter, *exit] along unit `dir` (negative values: backwards) over which
// `a` overlaps `b`; empty when *enter > *exit.
void SweepOverlapInterval(const ConvexPolygon& a, const Vec2& dir, const ConvexPolygon& b, double* enter, double* exit);

}  // namespace foresight::models
