#include "foresight/perception/tracking.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

#include "config_check.hpp"

namespace foresight::perception {
namespace {

constexpr int kMaxDetections = kMaxTracks;
constexpr double kForbidden = 1e9;

}  // namespace

TrackingStage::TrackingStage(const TrackingConfig& config) : config_(config) {
  const auto require = internal::RequireConfig;
  require(config.max_distance_m > 0.0, "tracking.max_distance_m", config.max_distance_m, "> 0");
  require(config.distance_scale_m > 0.0, "tracking.distance_scale_m", config.distance_scale_m, "> 0");
  require(config.chroma_scale > 0.0, "tracking.chroma_scale", config.chroma_scale, "> 0");
  require(config.area_log_scale > 0.0, "tracking.area_log_scale", config.area_log_scale, "> 0");
  require(config.class_change_cost >= 0.0, "tracking.class_change_cost", config.class_change_cost, ">= 0");
  require(config.max_cost > 0.0, "tracking.max_cost", config.max_cost, "> 0");
  require(config.keep_missed_frames >= 0, "tracking.keep_missed_frames", config.keep_missed_frames, ">= 0");
}

double TrackingStage::Cost(const TrackDetection& track, const TrackDetection& det) const {
  const double distance = (track.centroid_W - det.centroid_W).norm();
  if (distance > config_.max_distance_m) return std::numeric_limits<double>::infinity();
  const double chroma = std::hypot(track.chroma[0] - det.chroma[0], track.chroma[1] - det.chroma[1]);
  const double area = std::abs(std::log(std::max(det.area_m2, 1e-9) / std::max(track.area_m2, 1e-9)));
  const double cost = distance / config_.distance_scale_m + chroma / config_.chroma_scale +
                      area / config_.area_log_scale +
                      (track.shape_class != det.shape_class ? config_.class_change_cost : 0.0);
  return cost <= config_.max_cost ? cost : std::numeric_limits<double>::infinity();
}

void TrackingStage::Calc(std::span<const TrackDetection> detections, TrackerState* state, std::span<int> ids) const {
  const int D = std::min(static_cast<int>(detections.size()), kMaxDetections);
  const int T = state->num_tracks;
  // Square assignment over detections + tracks: a detection may pair with a track, or start a
  // new track (cost max_cost); a track may pair, or miss this frame (cost max_cost).
  std::array<float, kMaxDetections * kMaxTracks> pair{};
  for (int i = 0; i < D; ++i) {
    for (int j = 0; j < T; ++j) {
      const double c = Cost(state->tracks[static_cast<std::size_t>(j)].last, detections[static_cast<std::size_t>(i)]);
      pair[static_cast<std::size_t>(i) * kMaxTracks + static_cast<std::size_t>(j)] =
          static_cast<float>(std::isfinite(c) ? c : kForbidden);
    }
  }
  const int n = D + T;
  auto cost = [&](int i, int j) -> double {  // 0-based
    if (i < D && j < T) return pair[static_cast<std::size_t>(i) * kMaxTracks + static_cast<std::size_t>(j)];
    if (i >= D && j >= T) return 0.0;
    return config_.max_cost;
  };
  // Hungarian method (potentials u, v; p[j] = row matched to column j), 1-based.
  constexpr int kN = kMaxDetections + kMaxTracks + 1;
  std::array<double, kN> u{}, v{}, minv{};
  std::array<int, kN> p{}, way{};
  std::array<bool, kN> used{};
  for (int i = 1; i <= n; ++i) {
    p[0] = i;
    int j0 = 0;
    std::fill_n(minv.begin(), n + 1, std::numeric_limits<double>::infinity());
    std::fill_n(used.begin(), n + 1, false);
    do {
      used[static_cast<std::size_t>(j0)] = true;
      const int i0 = p[static_cast<std::size_t>(j0)];
      double delta = std::numeric_limits<double>::infinity();
      int j1 = 0;
      for (int j = 1; j <= n; ++j) {
        if (used[static_cast<std::size_t>(j)]) continue;
        const double cur = cost(i0 - 1, j - 1) - u[static_cast<std::size_t>(i0)] - v[static_cast<std::size_t>(j)];
        if (cur < minv[static_cast<std::size_t>(j)])
          minv[static_cast<std::size_t>(j)] = cur, way[static_cast<std::size_t>(j)] = j0;
        if (minv[static_cast<std::size_t>(j)] < delta) delta = minv[static_cast<std::size_t>(j)], j1 = j;
      }
      for (int j = 0; j <= n; ++j) {
        if (used[static_cast<std::size_t>(j)]) {
          u[static_cast<std::size_t>(p[static_cast<std::size_t>(j)])] += delta;
          v[static_cast<std::size_t>(j)] -= delta;
        } else {
          minv[static_cast<std::size_t>(j)] -= delta;
        }
      }
      j0 = j1;
    } while (p[static_cast<std::size_t>(j0)] != 0);
    do {
      const int j1 = way[static_cast<std::size_t>(j0)];
      p[static_cast<std::size_t>(j0)] = p[static_cast<std::size_t>(j1)];
      j0 = j1;
    } while (j0 != 0);
  }

  // New state: matched and new tracks first, then tracks that missed this frame.
  TrackerState next;
  next.next_id = state->next_id;
  std::array<int, kMaxTracks> track_of_detection{};
  track_of_detection.fill(-1);
  std::array<bool, kMaxTracks> track_matched{};
  for (int j = 1; j <= T; ++j) {
    const int i = p[static_cast<std::size_t>(j)] - 1;
    if (i < D && pair[static_cast<std::size_t>(i * kMaxTracks + j - 1)] < kForbidden) {
      track_of_detection[static_cast<std::size_t>(i)] = j - 1;
      track_matched[static_cast<std::size_t>(j - 1)] = true;
    }
  }
  for (int i = 0; i < D; ++i) {
    Track t;
    const int j = track_of_detection[static_cast<std::size_t>(i)];
    t.id = j >= 0 ? state->tracks[static_cast<std::size_t>(j)].id : next.next_id++;
    t.last = detections[static_cast<std::size_t>(i)];
    ids[static_cast<std::size_t>(i)] = t.id;
    next.tracks[static_cast<std::size_t>(next.num_tracks++)] = t;
  }
  for (int i = D; i < static_cast<int>(detections.size()); ++i) ids[static_cast<std::size_t>(i)] = -1;
  for (int j = 0; j < T && next.num_tracks < kMaxTracks; ++j) {
    Track t = state->tracks[static_cast<std::size_t>(j)];
    if (track_matched[static_cast<std::size_t>(j)] || ++t.missed_frames > config_.keep_missed_frames) continue;
    next.tracks[static_cast<std::size_t>(next.num_tracks++)] = t;
  }
  *state = next;
}

}  // namespace foresight::perception
