#include "foresight/perception/pipeline.hpp"

#include <algorithm>
#include <chrono>
#include <stdexcept>
#include <string>

#include "config_check.hpp"

namespace foresight::perception {
namespace {

using Clock = std::chrono::steady_clock;

double Ms(Clock::time_point a, Clock::time_point b) { return std::chrono::duration<double, std::milli>(b - a).count(); }

constexpr int kMaxPieces = 4;
constexpr std::array<double, 3> kWatershedLevels = {0.5, 0.65, 0.8};
// Occlusion merge: pieces within this top height of each other, an occluder this much higher.
constexpr double kSameHeight_m = 0.008;
constexpr double kOccluderAbove_m = 0.01;
// Resting: a top this much higher than the support's.
constexpr double kRestingAbove_m = 0.015;

}  // namespace

PerceptionPipeline::PerceptionPipeline(const PerceptionConfig& config)
    : config_(config),
      point_cloud_(config.grid.workspace, config.camera.width_px, config.camera.height_px, config.point_cloud),
      table_plane_(config.table_plane),
      heightmap_(config.grid, config.heightmap),
      foreground_(config.grid, config.foreground),
      segmentation_(config.grid, config.segmentation),
      watershed_(config.grid),
      gap_line_(config.grid, config.segmentation.gap_depth_m, config.segmentation.gap_dark_ratio,
                config.gap_line_directions),
      fit_(config.grid, config.fit),
      tracking_(config.tracking),
      target_(config.target) {
  Message error;
  if (!CheckCamera(config.camera, &error))
    throw std::invalid_argument("perception config: " + std::string(error.view()));
  internal::RequireConfig(config.gap_line_min_evidence > 0.0 && config.gap_line_min_evidence <= 1.0,
                          "gap_line_min_evidence", config.gap_line_min_evidence, "in (0, 1]");
  internal::RequireConfig(config.gap_line_directions >= 1 && config.gap_line_directions <= 180, "gap_line_directions",
                          config.gap_line_directions, "1 .. 180");
  internal::RequireConfig(config.gap_line_min_evidence_library > 0.0 &&
                              config.gap_line_min_evidence_library <= config.gap_line_min_evidence,
                          "gap_line_min_evidence_library", config.gap_line_min_evidence_library,
                          "in (0, gap_line_min_evidence]");
  internal::RequireConfig(config.max_invalid_fraction >= 0.0 && config.max_invalid_fraction <= 1.0,
                          "max_invalid_fraction", config.max_invalid_fraction, "in [0, 1]");
}

PerceptionContext PerceptionPipeline::AllocateContext() const {
  PerceptionContext c;
  const auto cells = static_cast<std::size_t>(config_.grid.rows) * static_cast<std::size_t>(config_.grid.cols);
  const auto instances = 4 * static_cast<std::size_t>(config_.segmentation.max_instances);
  c.cloud = point_cloud_.AllocateOutput();
  c.heightmap = heightmap_.AllocateOutput();
  c.heightmap_scratch = heightmap_.AllocateScratch();
  c.foreground = foreground_.AllocateOutput();
  c.segmentation = segmentation_.AllocateOutput();
  c.segmentation_scratch = segmentation_.AllocateScratch();
  c.watershed_scratch = watershed_.AllocateScratch();
  c.gap_line_scratch = gap_line_.AllocateScratch();
  c.fit_scratch = fit_.AllocateScratch();
  c.piece_cells.resize(2 * cells);
  c.adjacency.resize(instances * instances);
  c.piece_offsets.resize(kMaxPieces + 1);
  c.instances.resize(instances);
  c.instance_order.resize(instances);
  c.target_scores.resize(instances);
  c.detections.resize(models::kMaxObjects);
  c.track_ids.resize(models::kMaxObjects);
  return c;
}

Observation PerceptionPipeline::AllocateObservation() const {
  Observation o;
  o.world.scene.objects.reserve(models::kMaxObjects);
  o.world.scene.workspace = config_.grid.workspace;
  return o;
}

PerceptionConfig FlushNeighbourSplitting(PerceptionConfig base) {
  base.segmentation.gap_dark_ratio = 0.85;
  base.segmentation.seam_half_length_cells = 5;
  base.segmentation.seam_min_gap_cells = 3;
  base.gap_line_min_evidence = 0.3;
  base.gap_line_min_evidence_library = 0.2;
  base.gap_line_directions = 36;
  base.split_composites = true;
  return base;
}

bool PerceptionPipeline::AcceptSplit(int i, int pieces, SplitRule rule, PerceptionContext* c) const {
  // The pieces in c->piece_cells / piece_offsets are fitted; the split is taken when enough of
  // them are library shapes (fitting better than the whole, unless the rule is kAllLibrary).
  Segmentation& seg = c->segmentation;
  InstanceEstimate& est = c->instances[static_cast<std::size_t>(i)];
  if (pieces < 2 || seg.num_instances + pieces - 1 > static_cast<int>(c->instances.size())) return false;
  std::array<InstanceEstimate, kMaxPieces> piece_fits;
  int matched = 0;
  for (int p = 0; p < pieces; ++p) {
    const auto b = static_cast<std::size_t>(c->piece_offsets[static_cast<std::size_t>(p)]);
    const auto e = static_cast<std::size_t>(c->piece_offsets[static_cast<std::size_t>(p) + 1]);
    InstanceEstimate& f = piece_fits[static_cast<std::size_t>(p)];
    fit_.Calc({c->piece_cells.data() + b, e - b}, c->heightmap, &c->fit_scratch, &f);
    const bool library = f.shape_class != models::ShapeClass::kUnknown;
    matched += library && (rule == SplitRule::kAllLibrary || f.match_iou > est.match_iou) ? 1 : 0;
  }
  if (rule == SplitRule::kOneBetter ? matched == 0 : matched < pieces) return false;
  const int first_new = seg.num_instances;
  if (!seg.SplitInstance(i, c->piece_cells, c->piece_offsets, pieces)) return false;
  est = piece_fits[0];
  for (int p = 1; p < pieces; ++p) {
    c->instances[static_cast<std::size_t>(first_new + p - 1)] = piece_fits[static_cast<std::size_t>(p)];
  }
  return true;
}

bool PerceptionPipeline::SplitInstance(int i, PerceptionContext* c) const {
  // Candidate splits: the watershed at rising marker levels, where every piece must be a
  // library shape fitting better than the whole; then the best gap line, where one piece must
  // be (the other is examined again as an instance of its own), or every piece when the line's
  // evidence is weak.
  Segmentation& seg = c->segmentation;
  const int min_piece = config_.segmentation.min_object_cells;
  for (double level : kWatershedLevels) {
    if (config_.split_watershed &&
        AcceptSplit(i,
                    watershed_.Split(seg.InstanceCells(i), level, kMaxPieces, min_piece, &c->watershed_scratch,
                                     c->piece_cells, c->piece_offsets),
                    SplitRule::kAllBetter, c)) {
      return true;
    }
  }
  if (!config_.split_gap_line) return false;
  double evidence = 0.0;
  const int pieces = gap_line_.Split(seg.InstanceCells(i), c->heightmap, config_.gap_line_min_evidence_library,
                                     min_piece, &c->gap_line_scratch, c->piece_cells, c->piece_offsets, &evidence);
  return AcceptSplit(i, pieces,
                     evidence < config_.gap_line_min_evidence ? SplitRule::kAllBetter : SplitRule::kOneBetter, c);
}

bool PerceptionPipeline::SplitComposite(int i, PerceptionContext* c) const {
  // A rect or cube fit whose composite seam shows: cut along the seam, kept when both parts are
  // library shapes.
  const InstanceEstimate& est = c->instances[static_cast<std::size_t>(i)];
  const CompositeConfig& cfg = config_.composite;
  const CompositeSeam seam =
      BestCompositeSeam(est.shape_class, est.X_WO, config_.grid, c->segmentation_scratch.gap.data());
  if (seam.whole == models::ShapeClass::kUnknown || seam.evidence < cfg.min_seam_evidence ||
      seam.evidence - seam.control < cfg.min_seam_margin) {
    return false;
  }
  const std::span<const std::int32_t> cells = c->segmentation.InstanceCells(i);
  const int n = static_cast<int>(cells.size()), cols = config_.grid.cols;
  int first = 0, last = n;
  for (const std::int32_t k : cells) {
    const double d = (config_.grid.CellToWorld(k / cols, k % cols) - seam.point_W).dot(seam.normal_W);
    c->piece_cells[static_cast<std::size_t>(d < 0.0 ? first++ : --last)] = k;
  }
  const int min_piece = config_.segmentation.min_object_cells;
  if (first < min_piece || n - first < min_piece) return false;
  c->piece_offsets[0] = 0, c->piece_offsets[1] = first, c->piece_offsets[2] = n;
  return AcceptSplit(i, 2, SplitRule::kAllLibrary, c);
}

void PerceptionPipeline::FitInstances(PerceptionContext* c) const {
  // Fit every instance; one that no library shape explains may be several same-coloured
  // objects touching: split it while a split explains it better (pieces appended to the list
  // are fitted, and split again, in their turn).
  Segmentation& seg = c->segmentation;
  const int min_piece = config_.segmentation.min_object_cells;
  for (int i = 0; i < seg.num_instances; ++i) {
    InstanceEstimate& est = c->instances[static_cast<std::size_t>(i)];
    fit_.Calc(seg.InstanceCells(i), c->heightmap, &c->fit_scratch, &est);
    while ((config_.split_watershed || config_.split_gap_line) && est.shape_class == models::ShapeClass::kUnknown &&
           est.cells >= 2 * min_piece && SplitInstance(i, c)) {
    }
    while (config_.split_composites && est.shape_class != models::ShapeClass::kUnknown && SplitComposite(i, c)) {
    }
  }
}

void PerceptionPipeline::MergeOccluded(PerceptionContext* c) const {
  Segmentation& seg = c->segmentation;
  const int n = seg.num_instances, rows = config_.grid.rows, cols = config_.grid.cols;
  if (n < 3) return;
  // Which instances touch (4-neighbour cells).
  std::uint8_t* adj = c->adjacency.data();
  std::fill_n(adj, n * n, std::uint8_t{0});
  std::int32_t* label = seg.labels.ptr<std::int32_t>();
  for (int r = 0; r < rows; ++r) {
    for (int col = 0; col < cols; ++col) {
      const int k = r * cols + col, a = label[k];
      if (a < 0) continue;
      for (const int b : {col + 1 < cols ? label[k + 1] : -1, r + 1 < rows ? label[k + cols] : -1}) {
        if (b >= 0 && b != a) adj[a * n + b] = adj[b * n + a] = 1;
      }
    }
  }
  const double chroma_tol = config_.segmentation.chroma_tolerance;
  auto chroma = [](const InstanceEstimate& e) {
    const double sum = std::max(1.0, static_cast<double>(e.mean_rgb[0] + e.mean_rgb[1] + e.mean_rgb[2]));
    return models::Vec2(e.mean_rgb[0] / sum, e.mean_rgb[1] / sum);
  };
  const models::HeightmapGrid& grid = config_.grid;
  auto cell_of = [&](const models::Vec2& p) {
    const int r = static_cast<int>(std::lround((p.x() - grid.workspace.x_min_m) / grid.resolution_m));
    const int col = static_cast<int>(std::lround((p.y() - grid.workspace.y_min_m) / grid.resolution_m));
    return r < 0 || col < 0 || r >= rows || col >= cols ? -1 : r * cols + col;
  };
  for (int a = 0; a < n; ++a) {
    for (int b = a + 1; b < n; ++b) {
      InstanceEstimate& ea = c->instances[static_cast<std::size_t>(a)];
      const InstanceEstimate& eb = c->instances[static_cast<std::size_t>(b)];
      // Two separate pieces of one colour and height ...
      if (ea.cells == 0 || eb.cells == 0 || adj[a * n + b] != 0) continue;
      if ((chroma(ea) - chroma(eb)).norm() > chroma_tol || std::abs(ea.height_m - eb.height_m) > kSameHeight_m)
        continue;
      // ... both touching one taller instance ...
      int o = -1;
      for (int k = 0; k < n && o < 0; ++k) {
        const InstanceEstimate& ek = c->instances[static_cast<std::size_t>(k)];
        if (adj[a * n + k] && adj[b * n + k] && ek.height_m > std::max(ea.height_m, eb.height_m) + kOccluderAbove_m)
          o = k;
      }
      if (o < 0) continue;
      // ... which covers the whole line between their centroids.
      const models::Vec2 ca = ea.centroid_W, cb = eb.centroid_W;
      const double length = (cb - ca).norm();
      bool covered = length > 0.0;
      for (double t = 0.0; t <= length && covered; t += 0.5 * grid.resolution_m) {
        const int k = cell_of(ca + (t / length) * (cb - ca));
        covered = k >= 0 && (label[k] == a || label[k] == b || label[k] == o);
      }
      if (!covered) continue;
      // The merged instance: both pieces (visible), then the occluder's cells inside their joint
      // bounding box along the line between them (hidden).
      const models::Vec2 u = (cb - ca) / length, v(-u.y(), u.x());
      double t_lo = 1e9, t_hi = -1e9, s_lo = 1e9, s_hi = -1e9;
      int m = 0;
      for (const int piece : {a, b}) {
        for (std::int32_t k : seg.InstanceCells(piece)) {
          const models::Vec2 d = grid.CellToWorld(k / cols, k % cols) - ca;
          t_lo = std::min(t_lo, d.dot(u)), t_hi = std::max(t_hi, d.dot(u));
          s_lo = std::min(s_lo, d.dot(v)), s_hi = std::max(s_hi, d.dot(v));
          c->piece_cells[static_cast<std::size_t>(m++)] = k;
        }
      }
      const int visible = m;
      for (std::int32_t k : seg.InstanceCells(o)) {
        const models::Vec2 d = grid.CellToWorld(k / cols, k % cols) - ca;
        if (d.dot(u) >= t_lo && d.dot(u) <= t_hi && d.dot(v) >= s_lo && d.dot(v) <= s_hi) {
          c->piece_cells[static_cast<std::size_t>(m++)] = k;
        }
      }
      if (!seg.ReplaceCells(a, {c->piece_cells.data(), static_cast<std::size_t>(m)})) return;
      for (std::int32_t k : seg.InstanceCells(a).first(static_cast<std::size_t>(visible))) label[k] = a;
      seg.ranges[static_cast<std::size_t>(b)] = {0, 0};
      c->instances[static_cast<std::size_t>(b)].cells = 0;
      fit_.Calc(seg.InstanceCells(a), static_cast<std::size_t>(visible), c->heightmap, &c->fit_scratch, &ea);
      for (int k = 0; k < n; ++k) adj[a * n + k] = adj[k * n + a] = adj[a * n + k] | adj[b * n + k];
    }
  }
}

// The camera self-check: the table as this frame sees it; a pose off beyond the warning degrades
// the frame, and with correction on the frame is projected again with the corrected pose.
void PerceptionPipeline::CheckCameraPose(const RgbdInput& input, PerceptionContext* c, Observation* out) const {
  table_plane_.Calc(c->cloud, &out->table);
  const TablePlane& table = out->table;
  if (!table.found) return;
  const bool correct = config_.table_plane.correct;
  if (correct) {
    RgbdInput corrected = input;  // cv::Mat headers: shared, not copied
    corrected.camera.X_WC = table.X_WC_corrected;
    point_cloud_.Calc(corrected, &c->cloud);
  }
  if (!table.beyond_warning || out->status != FrameStatus::kOk) return;
  out->status = FrameStatus::kDegraded;
  out->message.Set(
      "camera: the table is seen tilted %.2f deg and %.1f mm off z = 0 under the camera: the configured "
      "pose is off (%s)",
      table.tilt_deg, 1e3 * table.table_height_m,
      correct ? "corrected for this frame" : "not corrected: set table_plane.correct, or calibrate");
}

void PerceptionPipeline::Perceive(const RgbdInput& input, const TargetRequest& request, PerceptionContext* c,
                                  Observation* out) const {
  const Clock::time_point t0 = Clock::now();
  out->status = FrameStatus::kOk;
  out->target_status = TargetStatus::kNotFound;
  out->message.Clear();
  out->world.scene.objects.clear();
  out->world.scene.workspace = config_.grid.workspace;
  out->world.scene.target = -1;
  out->world.state = {};
  out->num_objects = 0;
  out->times = {};
  auto finish_invalid = [&]() {
    out->status = FrameStatus::kInvalidInput;
    out->times.total_ms = Ms(t0, Clock::now());
  };

  // Input checks, then the stages in order, each timed.
  if (!CheckFrame(input, config_.camera.width_px, config_.camera.height_px, &out->message)) return finish_invalid();
  point_cloud_.Calc(input, &c->cloud);
  const Clock::time_point t1 = Clock::now();
  if (c->cloud.roi_pixels == 0) {
    out->message.Set("camera: the workspace is not in view of X_WC");
    return finish_invalid();
  }
  if (c->cloud.size == 0) {
    if (c->cloud.invalid_pixels == c->cloud.roi_pixels) {
      out->message.Set("depth: no valid pixel sees the workspace (all are 0, NaN or inf)");
    } else {
      out->message.Set("depth: no point lies over the workspace between z %g and %g m (the view is blocked)",
                       config_.point_cloud.z_min_m, config_.point_cloud.z_max_m);
    }
    return finish_invalid();
  }
  CheckCameraPose(input, c, out);
  const Clock::time_point t1_table = Clock::now();
  const double invalid_fraction = static_cast<double>(c->cloud.invalid_pixels) / c->cloud.roi_pixels;
  if (invalid_fraction > config_.max_invalid_fraction) {
    out->status = FrameStatus::kDegraded;
    out->message.Set(
        "depth: %.0f%% of the pixels viewing the workspace have no measurement (0, NaN or inf); "
        "objects there may be missing",
        100.0 * invalid_fraction);
  }
  if (input.rgb.empty() && out->status == FrameStatus::kOk) {
    out->status = FrameStatus::kDegraded;
    out->message.Set("rgb: image is empty; segmented by depth alone, no target by colour");
  }
  heightmap_.Calc(c->cloud, input.rgb, &c->heightmap_scratch, &c->heightmap);
  const Clock::time_point t2 = Clock::now();
  foreground_.Calc(c->heightmap, &c->foreground);
  const Clock::time_point t3 = Clock::now();
  segmentation_.Calc(c->heightmap, c->foreground, &c->segmentation_scratch, &c->segmentation);
  const Clock::time_point t4 = Clock::now();
  FitInstances(c);
  MergeOccluded(c);
  const Clock::time_point t5 = Clock::now();

  // The world: objects in order of decreasing area, at most kMaxObjects.
  Segmentation& seg = c->segmentation;
  std::int32_t* order = c->instance_order.data();
  for (int i = 0; i < seg.num_instances; ++i) order[i] = i;
  std::sort(order, order + seg.num_instances, [c](std::int32_t a, std::int32_t b) {
    const int na = c->instances[static_cast<std::size_t>(a)].cells,
              nb = c->instances[static_cast<std::size_t>(b)].cells;
    return na > nb || (na == nb && a < b);
  });
  int live = 0;
  while (live < seg.num_instances && c->instances[static_cast<std::size_t>(order[live])].cells > 0) ++live;
  const int n = std::min(live, models::kMaxObjects);
  if (live > models::kMaxObjects && out->status == FrameStatus::kOk) {
    out->status = FrameStatus::kDegraded;
    out->message.Set("segmentation: %d instances, kept the %d largest", live, models::kMaxObjects);
  }
  const double view_quality = 1.0 - invalid_fraction;
  for (int j = 0; j < n; ++j) {
    const InstanceEstimate& est = c->instances[static_cast<std::size_t>(order[j])];
    ObjectEstimate& obj = out->objects[static_cast<std::size_t>(j)];
    obj = ObjectEstimate{};
    obj.instance = order[j];
    obj.fit = est;
    models::ObjectModel model;
    if (est.shape_class != models::ShapeClass::kUnknown) {
      model = models::MakeObjectModel(est.shape_class, Eigen::Matrix3d::Identity(), nullptr);
      obj.confidence = est.match_iou;
    } else {
      model = models::MakeUnknownObjectModel(est.footprint_O, est.height_m);
      obj.confidence = std::min(1.0, est.area_m2 / std::max(est.footprint_O.Area(), 1e-12));
    }
    obj.confidence *= (est.truncated ? 0.5 : 1.0) * view_quality;
    out->world.scene.objects.push_back(model);
    out->world.state.pose(j) = est.X_WO;
    if (!config_.grid.workspace.Contains(est.centroid_W))
      out->world.state.flags[static_cast<std::size_t>(j)] |= models::kOutOfWorkspace;
    TrackDetection& det = c->detections[static_cast<std::size_t>(j)];
    det.centroid_W = est.centroid_W;
    det.shape_class = est.shape_class;
    det.area_m2 = est.area_m2;
    const float sum = est.mean_rgb[0] + est.mean_rgb[1] + est.mean_rgb[2];
    det.chroma =
        sum > 0.0f ? std::array<float, 2>{est.mean_rgb[0] / sum, est.mean_rgb[1] / sum} : std::array<float, 2>{};
  }
  out->world.state.num_objects = n;
  out->num_objects = n;
  // Support: the highest lower object whose footprint holds this object's centroid.
  for (int j = 0; j < n; ++j) {
    const InstanceEstimate& ej = out->objects[static_cast<std::size_t>(j)].fit;
    double support_top = -1.0;
    for (int i = 0; i < n; ++i) {
      const InstanceEstimate& ei = out->objects[static_cast<std::size_t>(i)].fit;
      if (i == j || ej.height_m < ei.height_m + kRestingAbove_m || ei.height_m <= support_top) continue;
      if (!models::WorldFootprint(out->world.scene, out->world.state, i).Contains(ej.centroid_W)) continue;
      support_top = ei.height_m;
      out->world.scene.objects[static_cast<std::size_t>(j)].resting_on = i;
    }
  }

  // Identities, then the target.
  tracking_.Calc({c->detections.data(), static_cast<std::size_t>(n)}, &c->tracker, c->track_ids);
  for (int j = 0; j < n; ++j)
    out->objects[static_cast<std::size_t>(j)].track_id = c->track_ids[static_cast<std::size_t>(j)];
  const Clock::time_point t6 = Clock::now();
  TargetResult target;
  target_.Calc(seg, c->heightmap, c->target_scores, &target);
  for (int j = 0; j < n; ++j) {
    ObjectEstimate& obj = out->objects[static_cast<std::size_t>(j)];
    obj.target_score = c->target_scores[static_cast<std::size_t>(obj.instance)];
  }
  auto object_of = [&](auto match) {
    for (int j = 0; j < n; ++j) {
      if (match(out->objects[static_cast<std::size_t>(j)])) return j;
    }
    return -1;
  };
  int target_object = -1;
  if (request.kind == TargetRequest::Kind::kByTrack) {
    target_object = object_of([&](const ObjectEstimate& o) { return o.track_id == request.track_id; });
    out->target_status = target_object >= 0 ? TargetStatus::kFound : TargetStatus::kNotFound;
    if (target_object < 0 && out->message.empty())
      out->message.Set("target: track %d is not in this frame", request.track_id);
  } else {
    if (target.status == TargetStatus::kFound) {
      target_object = object_of([&](const ObjectEstimate& o) { return o.instance == target.instance; });
    }
    out->target_status =
        target.status == TargetStatus::kFound && target_object < 0 ? TargetStatus::kNotFound : target.status;
    if (out->message.empty() && out->target_status == TargetStatus::kNotFound) {
      out->message.Set("target: not found (no object has %.0f%% of its cells in the target colour range; best %.0f%%)",
                       100.0 * config_.target.min_fraction, 100.0 * target.score);
    } else if (out->message.empty() && out->target_status == TargetStatus::kAmbiguous) {
      out->message.Set("target: ambiguous (%d objects are in the target colour range); none chosen", target.candidates);
    }
  }
  out->world.scene.target = out->target_status == TargetStatus::kFound ? target_object : -1;
  const Clock::time_point t7 = Clock::now();

  out->times = {Ms(t0, t1), Ms(t1, t1_table), Ms(t1_table, t2), Ms(t2, t3), Ms(t3, t4),
                Ms(t4, t5), Ms(t5, t6),       Ms(t6, t7),       Ms(t0, t7)};
}

PerceptionObserver::PerceptionObserver(const PerceptionConfig& config)
    : pipeline_(config), context_(pipeline_.AllocateContext()), observation_(pipeline_.AllocateObservation()) {}

const Observation& PerceptionObserver::Observe(const RgbdInput& input, const TargetRequest& request) {
  pipeline_.Perceive(input, request, &context_, &observation_);
  return observation_;
}

}  // namespace foresight::perception
