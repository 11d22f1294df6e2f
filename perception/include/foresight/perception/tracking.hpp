// Stage 7: object identities across consecutive frames.
//
// Input: this frame's detections (centroid, class, area, colour) and the TrackerState left by
// the previous frame. Output: a track id per detection; the state is updated in place. The
// assignment minimises the summed cost over all pairs (Hungarian method), where a pair costs
//   |centroid shift| / distance_scale + |chroma difference| / chroma_scale
//   + |ln(area ratio)| / area_log_scale + class_change_cost (when the library class differs),
// and pairs beyond max_distance_m or max_cost are not allowed: such a detection starts a new
// track, such a track counts a missed frame and is forgotten after keep_missed_frames.
// The state is a plain value outside the stage: copy it to save or restore tracking.
// Run time: no allocation, no throw.
#pragma once

#include <array>
#include <span>

#include "foresight/models/geometry.hpp"
#include "foresight/models/shapes.hpp"

namespace foresight::perception {

inline constexpr int kMaxTracks = 64;

struct TrackDetection {
  models::Vec2 centroid_W = models::Vec2::Zero();  // footprint area centroid, m
  models::ShapeClass shape_class = models::ShapeClass::kUnknown;
  double area_m2 = 0.0;
  std::array<float, 2> chroma{};  // (r, g) / (r + g + b); zeros without colour
};

struct Track {
  int id = -1;
  TrackDetection last{};
  int missed_frames = 0;
};

struct TrackerState {
  std::array<Track, kMaxTracks> tracks{};
  int num_tracks = 0;
  int next_id = 0;
};

struct TrackingConfig {
  double max_distance_m = 0.2;  // a push moves an object at most 0.15 m
  double distance_scale_m = 0.03;
  double chroma_scale = 0.03;
  double area_log_scale = 0.3;
  double class_change_cost = 1.0;
  double max_cost = 8.0;
  int keep_missed_frames = 5;
};

class TrackingStage {
 public:
  // Throws std::invalid_argument naming the field when the configuration is unusable.
  explicit TrackingStage(const TrackingConfig& config);

  // Writes ids[i] for detections[i] (ids.size() >= detections.size(), at most kMaxTracks
  // detections) and updates *state.
  void Calc(std::span<const TrackDetection> detections, TrackerState* state, std::span<int> ids) const;

  double Cost(const TrackDetection& track, const TrackDetection& detection) const;  // inf when gated

 private:
  TrackingConfig config_;
};

}  // namespace foresight::perception
