// The perception pipeline: an RGB-D frame -> the planner's planar world, on one CPU core.
//
//   RgbdInput -> PointCloudStage -> HeightmapStage -> ForegroundStage -> SegmentationStage
//             -> InstanceFitStage (+ WatershedSplitter, GapLineSplitter for instances no single
//                library shape explains; a composite seam cut for rect and cube fits)
//             -> occlusion merge (same-coloured pieces of one object cut apart by a taller object
//                lying across it become one instance, completed under the occluder)
//             -> TrackingStage -> target (TargetStage by colour, or a given track)
//             -> Observation { status, models::PlanarWorld, per-object estimates }
// An object whose top is well above another's and whose centre lies on that one's footprint is
// marked as resting on it (models::ObjectModel::resting_on).
//
// Configure time: the constructor validates the configuration (throws std::invalid_argument
// naming the field), AllocateContext() and AllocateObservation() size every buffer. Run time:
// Perceive() is const, allocates nothing and never throws; bad input gives kInvalidInput with
// a message naming what is wrong, questionable input gives kDegraded with lowered confidences.
// State (the buffers, the tracks) lives in the PerceptionContext: one context per camera
// stream and thread; a pipeline may be shared by several threads.
#pragma once

#include <array>
#include <cstdint>
#include <vector>

#include "foresight/models/world_state.hpp"
#include "foresight/perception/composite.hpp"
#include "foresight/perception/foreground.hpp"
#include "foresight/perception/heightmap.hpp"
#include "foresight/perception/instance_fit.hpp"
#include "foresight/perception/point_cloud.hpp"
#include "foresight/perception/rgbd_input.hpp"
#include "foresight/perception/segmentation.hpp"
#include "foresight/perception/table_plane.hpp"
#include "foresight/perception/target.hpp"
#include "foresight/perception/tracking.hpp"

namespace foresight::perception {

struct PerceptionConfig {
  models::CameraModel camera{};  // the image size every frame must have; intrinsics and pose come per frame
  models::HeightmapGrid grid{};
  PointCloudConfig point_cloud{};
  TablePlaneConfig table_plane{};  // the camera self-check (and optional correction)
  HeightmapConfig heightmap{};
  ForegroundConfig foreground{};
  SegmentationConfig segmentation{};
  // Split instances that no single library shape explains: at a neck (watershed), or along a
  // straight line seen as a gap by at least gap_line_min_evidence of its cells.
  bool split_watershed = true;
  bool split_gap_line = true;
  double gap_line_min_evidence = 0.5;
  // A line with less evidence, down to this, still splits when every piece is a library shape
  // fitting better than the whole.
  double gap_line_min_evidence_library = 0.5;
  int gap_line_directions = 12;  // candidate line directions, over half a turn
  // Split a rect or cube fit whose composite seam shows (composite.hpp): two flush cubes, two
  // flush half-cubes.
  bool split_composites = false;
  CompositeConfig composite{};
  InstanceFitConfig fit{};
  TargetConfig target{};
  TrackingConfig tracking{};
  // Frames with more of the workspace view invalid (0, NaN, inf) than this are kDegraded.
  double max_invalid_fraction = 0.3;
};

enum class FrameStatus : std::uint8_t {
  kOk,            // the estimate is complete
  kDegraded,      // usable, with lowered confidences (see message): holes, no colour, truncation
  kInvalidInput,  // nothing estimated (see message); world holds no objects
};

// Which instance is the target: by the configured colour range, or the instance carrying a
// given track id (as returned in an earlier Observation).
struct TargetRequest {
  enum class Kind : std::uint8_t { kByColour, kByTrack };
  Kind kind = Kind::kByColour;
  int track_id = -1;

  static TargetRequest ByColour() { return {}; }
  static TargetRequest ByTrack(int id) { return {Kind::kByTrack, id}; }
};

struct ObjectEstimate {
  int track_id = -1;
  int instance = -1;          // label in this frame's segmentation
  double confidence = 0.0;    // [0, 1]: the library fit's IoU (unknown: the outline's coverage), halved when truncated
  double target_score = 0.0;  // fraction of the cells in the target colour range
  InstanceEstimate fit{};
};

// Wall time of each stage of the last Perceive(), ms (steady clock).
struct StageTimes {
  double point_cloud_ms = 0.0;
  double table_plane_ms = 0.0;  // the camera self-check, with the corrected projection when on
  double heightmap_ms = 0.0;
  double foreground_ms = 0.0;
  double segmentation_ms = 0.0;
  double fit_ms = 0.0;  // including watershed splits
  double tracking_ms = 0.0;
  double target_ms = 0.0;
  double total_ms = 0.0;
};

struct Observation {
  FrameStatus status = FrameStatus::kOk;
  TargetStatus target_status = TargetStatus::kNotFound;
  Message message;  // the first problem (invalid input, degradation, target not found); empty when none
  // Objects 0 .. n-1 in order of decreasing area; world.scene.target is the target's index, or
  // -1 when target_status is not kFound (never a guess).
  models::PlanarWorld world;
  std::array<ObjectEstimate, models::kMaxObjects> objects{};
  int num_objects = 0;
  TablePlane table{};  // the camera self-check of this frame
  StageTimes times{};
};

struct PerceptionContext {
  PerceptionContext() = default;
  PerceptionContext(const PerceptionContext&) = delete;  // holds cv::Mat buffers: copies would alias
  PerceptionContext& operator=(const PerceptionContext&) = delete;
  PerceptionContext(PerceptionContext&&) = default;
  PerceptionContext& operator=(PerceptionContext&&) = default;

  PointCloud cloud;
  HeightmapStage::Scratch heightmap_scratch;
  Heightmap heightmap;
  ForegroundMask foreground;
  Segmentation segmentation;
  SegmentationScratch segmentation_scratch;
  WatershedSplitter::Scratch watershed_scratch;
  GapLineSplitter::Scratch gap_line_scratch;
  InstanceFitStage::Scratch fit_scratch;
  std::vector<std::int32_t> piece_cells, piece_offsets;
  std::vector<std::uint8_t> adjacency;  // instance x instance
  std::vector<InstanceEstimate> instances;
  std::vector<std::int32_t> instance_order;
  std::vector<double> target_scores;
  std::vector<TrackDetection> detections;
  std::vector<int> track_ids;
  TrackerState tracker;  // plain value: copy to save/restore tracking
};

// `base` with the cues that tell flush neighbours of one colour apart (the dark-point gap cue,
// seams in segmentation, weaker gap lines that cut into library shapes, composite seams). Not the
// default: with it the HIL fault matrix's recoveries plan a push the safety check refuses
// (docs/perception.md).
PerceptionConfig FlushNeighbourSplitting(PerceptionConfig base = {});

class PerceptionPipeline {
 public:
  explicit PerceptionPipeline(const PerceptionConfig& config = {});

  const PerceptionConfig& config() const { return config_; }
  PerceptionContext AllocateContext() const;
  Observation AllocateObservation() const;

  // Perceives one frame. `context` and `out` must come from this pipeline's Allocate*().
  void Perceive(const RgbdInput& input, const TargetRequest& request, PerceptionContext* context,
                Observation* out) const;

 private:
  void CheckCameraPose(const RgbdInput& input, PerceptionContext* context, Observation* out) const;
  void FitInstances(PerceptionContext* context) const;
  enum class SplitRule : std::uint8_t { kAllBetter, kOneBetter, kAllLibrary };
  bool AcceptSplit(int i, int pieces, SplitRule rule, PerceptionContext* context) const;
  bool SplitInstance(int i, PerceptionContext* context) const;
  bool SplitComposite(int i, PerceptionContext* context) const;
  void MergeOccluded(PerceptionContext* context) const;

  PerceptionConfig config_;
  PointCloudStage point_cloud_;
  TablePlaneStage table_plane_;
  HeightmapStage heightmap_;
  ForegroundStage foreground_;
  SegmentationStage segmentation_;
  WatershedSplitter watershed_;
  GapLineSplitter gap_line_;
  InstanceFitStage fit_;
  TrackingStage tracking_;
  TargetStage target_;
};

// An observation source in one object (pipeline, context and observation): what an episode
// runner plugs in. Not thread-safe; Observe() allocates nothing after construction.
class PerceptionObserver {
 public:
  explicit PerceptionObserver(const PerceptionConfig& config = {});

  const Observation& Observe(const RgbdInput& input, const TargetRequest& request = {});
  const Observation& last() const { return observation_; }
  const PerceptionContext& context() const { return context_; }  // the last frame's buffers (pictures)
  void ForgetTracks() { context_.tracker = {}; }

 private:
  PerceptionPipeline pipeline_;
  PerceptionContext context_;
  Observation observation_;
};

}  // namespace foresight::perception
