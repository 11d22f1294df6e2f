// Scores top-down grasps of the target with the Robotiq 2F-85 footprint: 16 gripper yaws 22.5
// degrees apart (a parallel gripper is symmetric, so 8 distinct closing axes) times lateral
// offsets of the pads across the target. A grasp needs the open fingers to land clear of every
// object, each closing pad's path to meet the target before anything else, the target's width
// across the fingers to fit the 85 mm stroke, the pads to overlap the target, and the squeeze to
// hold: on each side the target meets its pad with a long face nearly square to the closing axis,
// a corner of moderate angle, or a curved side pressed on the pad's centre line, and a face
// against a corner is squeezed through the centroid. (Measured in the reference world: a triangle
// squeezed onto its 45-degree corners squirts out at every axis but the one square to its base,
// and swings out when gripped on base and apex 6 mm off-centre; a half cylinder pressed on its
// arc 6 mm off-centre swings out; boxes hold at every axis and offset.)
// The fingers are pre-shaped: they open only to the target's width across them plus
// open_margin_m on each side, or min_open_margin_m where that leaves less clearance than
// narrow_below_clearance_m and the narrower one leaves more (the 2F-85 takes any opening), so a
// neighbour beyond that is no obstacle. The score in [0, 1] grows with the clearance left to the
// nearest neighbour and is 1 only with at least sure_clearance_m on both sides.
//
// Exact 2-D polygon tests (separating axes) on a few small convex polygons per check, no FCL
// (bench/micro times Evaluate; it has not been compared with FCL). Evaluate is const,
// allocation-free and thread-safe.
#pragma once

#include "foresight/models/world_state.hpp"

namespace foresight::models {

struct GraspConfig {
  double max_opening_m = 0.085;
  double open_margin_m = 0.010;             // pre-shape: pad gap = target width + twice this, at most the stroke
  double min_open_margin_m = 0.005;         // ... or this, where the wider opening leaves less clearance than
  double narrow_below_clearance_m = 0.004;  // ... this
  double pad_width_m = 0.022;               // across the closing axis
  double pad_thickness_m = 0.00635;         // along the closing axis
  double width_margin_m = 0.004;            // the target must be narrower than the stroke by twice this
  double sure_clearance_m = 0.0010;         // clearance at which the score reaches 1 (foresight bench model's sweep)
  double min_pad_overlap_m = 0.008;         // pads must cover at least this much of the target
  // Stable squeeze (convex targets; round and multi-part ones always pass).
  double max_face_tilt_rad = 15.0 * kPi / 180.0;         // a face this close to square turns flat on the pad
  double min_face_length_m = 0.010;                      // shorter edges are facets of a curved side
  double corner_edge_m = 0.003;                          // shorter edges are a corner split by a tilt
  double min_corner_angle_rad = 80.0 * kPi / 180.0;      // sharper corners squirt out
  double curved_corner_angle_rad = 150.0 * kPi / 180.0;  // blunter vertices belong to a curved side
  double centre_line_tolerance_m = 0.002;  // a curve, or a face against a corner, this close to the pad centre line
  int num_yaws = 16;
  std::array<double, 3> lateral_offsets_m = {0.0, -0.006, 0.006};
  // Of equally scored grasps, one with the pads flat on faces first (else: the most clearance).
  // Off: the development suites do not separate the two rules (docs/benchmark-protocol.md).
  bool prefer_pads_flat = false;
};

struct Grasp {
  Pose2 pose_W;              // centre between the pads; yaw = direction of the closing axis
  double score = 0.0;        // [0, 1]
  double clearance_m = 0.0;  // to the nearest other object (negative: blocked)
  double width_m = 0.0;      // target width across the fingers
  double opening_m = 0.085;  // pad gap to open to before descending (the whole stroke unless pre-shaped)
  bool pads_flat = false;    // faces meet both pads square: the squeeze turns nothing (convex targets)
  bool feasible() const { return score > 0.0; }
};

// The score of a feasible grasp with clearance_m to the nearest neighbour: smooth from 0
// (touching) to 1 at config.sure_clearance_m and beyond.
double GraspScoreAtClearance(const GraspConfig& config, double clearance_m);

class GraspEvaluator {
 public:
  explicit GraspEvaluator(const GraspConfig& config = {});

  // Best grasp of scene.target in `state` over the closing axes (of equal scores, one with the pads
  // flat on faces if config.prefer_pads_flat, then the one with the most clearance); score 0 when
  // the target is gone or nothing fits.
  Grasp Evaluate(const PlanarScene& scene, const PlanarState& state) const;
  // Best grasp with the closing axis at yaw_rad (over the lateral offsets), the stroke centred on
  // the target along that axis.
  Grasp BestForYaw(const PlanarScene& scene, const PlanarState& state, double yaw_rad) const;
  // Score of one given grasp pose (the closing axis at pose.yaw_rad).
  Grasp Score(const PlanarScene& scene, const PlanarState& state, const Pose2& pose_W) const;

  const GraspConfig& config() const { return config_; }

 private:
  GraspConfig config_;
};

}  // namespace foresight::models
