#include "foresight/bench/perception_bench.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdio>
#include <limits>
#include <stdexcept>
#include <string_view>

#include "foresight/bench/camera_calibration_sim.hpp"
#include "foresight/bench/matching.hpp"
#include "foresight/bench/retrieval.hpp"
#include "foresight/bench/stats.hpp"
#include "foresight/bench/summary.hpp"
#include "foresight/models/random.hpp"
#include "foresight/perception/pipeline.hpp"
#include "foresight/sim_hil/dense_generator.hpp"
#include "foresight/sim_hil/ground_truth.hpp"
#include "foresight/sim_hil/reference_world.hpp"
#include "foresight/sim_hil/scene_view.hpp"
#include "foresight/sim_hil/suites.hpp"

namespace foresight::bench {
namespace {

using models::Vec2;

// Area centroid of a footprint (parts do not overlap).
Vec2 Centroid(const models::Footprint& f) {
  Vec2 c = Vec2::Zero();
  double area = 0.0;
  for (const models::ConvexPolygon& p : f.parts()) {
    c += p.Area() * p.Centroid();
    area += p.Area();
  }
  return area > 0.0 ? Vec2(c / area) : c;
}

// Yaw error when the two footprints do not share a body frame convention (another class, or a
// tilted or flipped ground-truth body): the smallest rotation of the estimate about its centroid
// that aligns it best with the truth (IoU within 0.01 of the best alignment).
double AlignmentYawError(const models::Footprint& est_W, const models::Footprint& gt_W) {
  const Vec2 ce = Centroid(est_W), cg = Centroid(gt_W);
  auto iou_at = [&](double delta) {
    const models::Pose2 X{cg.x(), cg.y(), delta};
    return FootprintIou(est_W.Transformed({-ce.x(), -ce.y(), 0.0}).Transformed(X), gt_W);
  };
  std::array<double, 360> iou{};
  double best = 0.0;
  for (int k = 0; k < 360; ++k)
    best = std::max(best, iou[static_cast<std::size_t>(k)] = iou_at((k - 180) * models::kRadPerDeg));
  double error = 180.0;
  for (int k = 0; k < 360; ++k) {
    if (iou[static_cast<std::size_t>(k)] < best - 0.01) continue;
    double refined = k - 180.0, refined_iou = iou[static_cast<std::size_t>(k)];
    for (int step = -10; step <= 10; ++step) {  // +-1 degree in tenths
      const double d = 0.1 * step;
      const double v = iou_at((k - 180.0 + d) * models::kRadPerDeg);
      if (v > refined_iou) refined_iou = v, refined = k - 180.0 + d;
    }
    error = std::min(error, std::abs(refined));
  }
  return error;
}

bool IsLibraryFootprint(const models::ObjectModel& m) {
  if (m.shape_class == models::ShapeClass::kUnknown || m.tilted) return false;
  const models::Footprint& lib = models::GetShape(m.shape_class).cross_section_B;
  if (lib.num_parts() != m.footprint_B.num_parts()) return false;
  for (int p = 0; p < lib.num_parts(); ++p) {
    if (lib.part(p).size() != m.footprint_B.part(p).size()) return false;
    for (int v = 0; v < lib.part(p).size(); ++v) {
      if ((lib.part(p)[v] - m.footprint_B.part(p)[v]).norm() > 1e-6) return false;
    }
  }
  return true;
}

constexpr std::array<const char*, 8> kStageNames = {"point_cloud",  "table_plane",  "heightmap", "foreground",
                                                    "segmentation", "instance_fit", "tracking",  "target"};

// Figures of one condition (scene set x noise).
struct Tally {
  int frames = 0, gt_objects = 0, detections = 0, true_positives = 0;
  int class_total = 0, class_correct = 0, target_correct = 0, unknown_detections = 0;
  std::vector<double> pos_mm, rot_deg, total_ms;
  std::array<std::vector<double>, kStageNames.size()> stage_ms;

  double Precision() const { return detections > 0 ? static_cast<double>(true_positives) / detections : 0.0; }
  double Recall() const { return gt_objects > 0 ? static_cast<double>(true_positives) / gt_objects : 0.0; }
  double F1() const {
    const double p = Precision(), r = Recall();
    return p + r > 0.0 ? 2.0 * p * r / (p + r) : 0.0;
  }
};

void AddTimes(const perception::StageTimes& t, Tally* tally) {
  const std::array<double, 8> s = {t.point_cloud_ms,  t.table_plane_ms, t.heightmap_ms, t.foreground_ms,
                                   t.segmentation_ms, t.fit_ms,         t.tracking_ms,  t.target_ms};
  for (std::size_t i = 0; i < s.size(); ++i) tally->stage_ms[i].push_back(s[i]);
  tally->total_ms.push_back(t.total_ms);
}

// Scores one observation against the truth; returns the number of true positives.
int Score(const perception::Observation& obs, const models::PlanarWorld& truth, bool full, Tally* tally) {
  const int n_est = obs.num_objects, n_gt = truth.state.num_objects;
  std::vector<models::Footprint> est_W, gt_W;
  for (int i = 0; i < n_est; ++i) est_W.push_back(models::WorldFootprint(obs.world.scene, obs.world.state, i));
  for (int j = 0; j < n_gt; ++j) gt_W.push_back(models::WorldFootprint(truth.scene, truth.state, j));
  const IouMatching match = MatchByIou(est_W, gt_W, 0.5);
  const std::vector<int>& gt_of_est = match.truth_of_estimate;
  const std::vector<int>& est_of_gt = match.estimate_of_truth;
  int tp = 0;
  ++tally->frames;
  tally->gt_objects += n_gt;
  tally->detections += n_est;
  for (int i = 0; i < n_est; ++i) {
    const int j = gt_of_est[static_cast<std::size_t>(i)];
    if (j < 0) continue;
    ++tp;
    if (!full) continue;
    const models::ObjectModel& em = obs.world.scene.objects[static_cast<std::size_t>(i)];
    const models::ObjectModel& gm = truth.scene.objects[static_cast<std::size_t>(j)];
    tally->pos_mm.push_back(
        1000.0 * (Centroid(est_W[static_cast<std::size_t>(i)]) - Centroid(gt_W[static_cast<std::size_t>(j)])).norm());
    if (!gm.tilted) {
      ++tally->class_total;
      tally->class_correct += em.shape_class == gm.shape_class ? 1 : 0;
    }
    if (em.shape_class == models::ShapeClass::kUnknown) {
      ++tally->unknown_detections;
    } else if (em.shape_class == gm.shape_class && IsLibraryFootprint(gm)) {
      tally->rot_deg.push_back(models::SymmetricAngleDistance(obs.world.state.pose(i).yaw_rad,
                                                              truth.state.pose(j).yaw_rad, gm.symmetry_order) /
                               models::kRadPerDeg);
    } else {
      tally->rot_deg.push_back(
          AlignmentYawError(est_W[static_cast<std::size_t>(i)], gt_W[static_cast<std::size_t>(j)]));
    }
  }
  tally->true_positives += tp;
  const int gt_target = truth.scene.target;
  if (full && obs.target_status == perception::TargetStatus::kFound && gt_target >= 0 &&
      est_of_gt[static_cast<std::size_t>(gt_target)] == obs.world.scene.target) {
    ++tally->target_correct;
  }
  return tp;
}

nlohmann::json Figures(const Tally& t) {
  auto stage = [&](double q) {
    nlohmann::json s;
    for (std::size_t i = 0; i < kStageNames.size(); ++i) s[kStageNames[i]] = Percentile(t.stage_ms[i], q);
    return s;
  };
  return {{"frames", t.frames},
          {"gt_objects", t.gt_objects},
          {"detections", t.detections},
          {"detection_precision", t.Precision()},
          {"detection_recall", t.Recall()},
          {"detection_f1", t.F1()},
          {"pos_err_mm_median", Median(t.pos_mm)},
          {"pos_err_mm_p90", Percentile(t.pos_mm, 90)},
          {"rot_err_deg_median", Median(t.rot_deg)},
          {"rot_err_deg_p90", Percentile(t.rot_deg, 90)},
          {"shape_class_accuracy", t.class_total > 0 ? static_cast<double>(t.class_correct) / t.class_total : 0.0},
          {"unknown_detections", t.unknown_detections},
          {"target_accuracy", t.frames > 0 ? static_cast<double>(t.target_correct) / t.frames : 0.0},
          {"ms_per_frame_p50", Median(t.total_ms)},
          {"ms_per_frame_p99", Percentile(t.total_ms, 99)},
          {"stage_ms_p50", stage(50)},
          {"stage_ms_p99", stage(99)}};
}

struct Method {
  const char* name;
  perception::SegmentationMethod method;
  bool watershed, gap_line;
};
constexpr std::array<Method, 6> kMethods = {
    {{"connected", perception::SegmentationMethod::kConnected, false, false},
     {"depth_edges", perception::SegmentationMethod::kDepthEdges, false, false},
     {"colour", perception::SegmentationMethod::kColour, false, false},
     {"colour_watershed", perception::SegmentationMethod::kColour, true, false},
     {"colour_gap_line", perception::SegmentationMethod::kColour, false, true},
     {"colour_watershed_gap_line", perception::SegmentationMethod::kColour, true, true}}};

// Retrieval on the suite with ground truth and with perception in the loop, same trials, at the
// suite's collision margin; figures by the retrieval summary's definitions.
nlohmann::json RetrievalCost(const PerceptionBenchOptions& opt) {
  EpisodeConfig config;
  config.iteration_budget = opt.retrieval_iterations;
  config.threads = opt.retrieval_threads;
  config.params = opt.params;
  config.collision_margin_m = sim_hil::DefaultCollisionMargin_m(opt.retrieval_suite);
  std::vector<EpisodeRow> truth_rows, seen_rows;
  int not_found = 0;
  for (const sim_hil::Scenario& scenario : sim_hil::LoadSuite(opt.retrieval_suite)) {
    for (int trial = 0; trial < opt.retrieval_trials; ++trial) {
      PerceptionObservation camera(true, static_cast<std::uint64_t>(trial), config.collision_margin_m);
      const EpisodeResult truth = RunEpisode(scenario, opt.retrieval_suite, trial, config);
      EpisodeResult seen = RunEpisode(scenario, opt.retrieval_suite, trial, config, &camera);
      not_found += seen.reason == "target_not_found" ? 1 : 0;
      truth_rows.push_back(EpisodeRowFromJson(ToJson(truth), "ground truth"));
      seen_rows.push_back(EpisodeRowFromJson(ToJson(seen), "perception"));
      if (opt.verbose) {
        std::printf("  retrieval %-10s trial %d  actions ground truth %d, perception %d (%s)\n", truth.scene.c_str(),
                    trial, truth.actions, seen.actions, seen.reason.c_str());
      }
    }
  }
  nlohmann::json j;
  j["suite"] = opt.retrieval_suite;
  j["collision_margin_mm"] = 1000.0 * config.collision_margin_m;
  j["trials_per_scene"] = opt.retrieval_trials;
  j["iterations_per_decision"] = opt.retrieval_iterations;
  j["threads"] = opt.retrieval_threads;
  for (const auto& [name, rows] : {std::pair{"ground_truth", &truth_rows}, std::pair{"perception", &seen_rows}}) {
    const RetrievalFigures f = ComputeFigures(*rows);
    j[name] = {{"episodes", f.episodes},
               {"completion", f.completion},
               {"actions_mean", f.actions_mean},
               {"actions_mean_se", f.actions_mean_se},
               {"actions_per_episode_mean", f.actions_per_episode_mean}};
  }
  const PairedFigures paired = ComparePaired(seen_rows, truth_rows);
  j["episodes_target_not_found"] = not_found;
  // Perception minus ground truth, on the same trials: per episode, and in VFT's figure.
  j["actions_per_episode_delta"] = paired.actions_per_episode_diff;
  j["actions_per_episode_delta_se"] = paired.actions_per_episode_diff_se;
  j["actions_delta"] = j["perception"]["actions_mean"].get<double>() - j["ground_truth"]["actions_mean"].get<double>();
  return j;
}

}  // namespace

perception::RgbdInput PerceptionInput(const sim_hil::RgbdFrame& frame) {
  return {frame.depth, frame.rgb, frame.camera.model};
}

sim_hil::Scenario RandomPackedScene(std::uint64_t seed, int n_objects) {
  models::RandomStream rng(models::HashKeys(seed, 0x9e4c));
  const int n = n_objects > 0 ? n_objects : 6 + static_cast<int>(rng.Below(7));
  sim_hil::Scenario scene;
  scene.source = "random-packed-" + std::to_string(seed);
  const models::Workspace ws;
  std::vector<models::Footprint> placed;
  for (int i = 0; i < n; ++i) {
    sim_hil::SceneObject o;
    o.shape = static_cast<models::ShapeClass>(rng.Below(models::kNumBuiltinShapes));
    const auto& c = sim_hil::kPublishedClutterRgb255[rng.Below(sim_hil::kPublishedClutterRgb255.size())];
    o.rgb = i == 0 ? sim_hil::kTargetRgb : Eigen::Vector3d(c[0], c[1], c[2]) / 255.0;
    o.rpy_rad = {0.0, 0.0, rng.Uniform(-models::kPi, models::kPi)};
    const models::Footprint& cross = models::GetShape(o.shape).cross_section_B;
    // The target near the centre; every other block slid out from a random placed one until it
    // clears everything by a random gap.
    const double gap_m = rng.Uniform(0.0005, 0.003);
    bool ok = false;
    for (int attempt = 0; attempt < 20 && !ok; ++attempt) {
      Vec2 p = ws.Center() + Vec2(rng.Uniform(-0.02, 0.02), rng.Uniform(-0.02, 0.02));
      Vec2 dir = Vec2::UnitX();
      if (i > 0) {
        const double phi = rng.Uniform(-models::kPi, models::kPi);
        dir = Vec2(std::cos(phi), std::sin(phi));
        p = Centroid(placed[rng.Below(placed.size())]);
      }
      for (double d = 0.0; d < 0.2 && !ok; d += 0.0005) {
        const Vec2 q = p + d * dir;
        const models::Footprint f = cross.Transformed({q.x(), q.y(), o.rpy_rad.z()});
        bool clear = (q - ws.Center()).cwiseAbs().maxCoeff() < 0.17;
        for (const models::Footprint& other : placed) clear = clear && models::FootprintOverlapDepth(f, other) < -gap_m;
        if (!clear) continue;
        ok = true;
        o.p_W = {q.x(), q.y(), 0.5 * models::GetShape(o.shape).height_m};
        placed.push_back(f);
      }
    }
    if (!ok) {
      if (i == 0) continue;
      break;
    }
    o.line = i + 1;
    scene.objects.push_back(o);
  }
  return scene;
}

namespace {

struct Scene {
  std::string name;
  bool published;
  models::PlanarWorld truth;
  std::vector<sim_hil::RenderBody> bodies;
  std::vector<sim_hil::RenderBody> mesh_bodies;  // the published block meshes (published scenes only)
};

// A noisy frame from the reference camera displaced on its mount (turned by `turn` about its own
// centre, then moved by shift_m), given to perception with the configured pose.
perception::RgbdInput DisplacedFrame(const Scene& scene, const Eigen::AngleAxisd& turn, const Eigen::Vector3d& shift_m,
                                     std::uint64_t seed, sim_hil::RgbdFrame* frame) {
  sim_hil::CameraConfig camera;
  camera.noise.enabled = true;
  camera.noise.seed = seed;
  camera.model.X_WC.linear() = turn.toRotationMatrix() * camera.model.X_WC.linear();
  camera.model.X_WC.translation() += shift_m;
  *frame = sim_hil::SceneRenderer(camera).RenderRgbd(scene.bodies);
  perception::RgbdInput input = PerceptionInput(*frame);
  input.camera = sim_hil::CameraConfig{}.model;
  return input;
}

// The default pipeline and one with the table-plane correction on, each frame through both.
struct PlainAndCorrected {
  static perception::PerceptionConfig Corrected() {
    perception::PerceptionConfig config;
    config.table_plane.correct = true;
    return config;
  }
  const perception::PerceptionPipeline plain, corrected{Corrected()};
  perception::PerceptionContext plain_context = plain.AllocateContext(),
                                corrected_context = corrected.AllocateContext();
  perception::Observation obs = plain.AllocateObservation();
  Tally plain_tally, corrected_tally;
  double plain_tilt_deg = 0.0;  // the self-check's measurement of the last frame (nan: no table)

  void Perceive(const perception::RgbdInput& input, const models::PlanarWorld& truth) {
    plain.Perceive(input, {}, &plain_context, &obs);
    Score(obs, truth, true, &plain_tally);
    plain_tilt_deg = obs.table.found ? obs.table.tilt_deg : std::numeric_limits<double>::quiet_NaN();
    corrected.Perceive(input, {}, &corrected_context, &obs);
    Score(obs, truth, true, &corrected_tally);
  }
};

// The published scenes seen by a camera tilted 2 degrees on its mount (a different direction
// per scene), without and with the table-plane correction.
nlohmann::json TiltedCamera(const std::vector<Scene>& scenes) {
  constexpr double kTilt_deg = 2.0;
  PlainAndCorrected p;
  std::vector<double> measured_deg;
  for (std::size_t s = 0; s < scenes.size(); ++s) {
    if (!scenes[s].published) continue;
    sim_hil::RgbdFrame frame;
    const double axis_rad = 2.0 * models::kPi * static_cast<double>(s) / 7.0;
    const Eigen::AngleAxisd turn(kTilt_deg * models::kRadPerDeg,
                                 Eigen::Vector3d(std::cos(axis_rad), std::sin(axis_rad), 0.0));
    const perception::RgbdInput input =
        DisplacedFrame(scenes[s], turn, Eigen::Vector3d::Zero(), 104729 * s + 5, &frame);
    p.Perceive(input, scenes[s].truth);
    if (!std::isnan(p.plain_tilt_deg)) measured_deg.push_back(p.plain_tilt_deg);
  }
  return {{"tilt_2deg_pos_err_mm_median", Median(p.plain_tally.pos_mm)},
          {"tilt_2deg_pos_err_mm_median_corrected", Median(p.corrected_tally.pos_mm)},
          {"tilt_2deg_detection_f1", p.plain_tally.F1()},
          {"tilt_2deg_detection_f1_corrected", p.corrected_tally.F1()},
          {"tilt_2deg_measured_deg_median", Median(measured_deg)},
          {"tilt_2deg_measured_deg_max",
           measured_deg.empty() ? 0.0 : *std::max_element(measured_deg.begin(), measured_deg.end())}};
}

// The published scenes seen by a camera jittered per frame, as a loose mount vibrates: up to
// 3 mm along each axis and 0.3 degrees about a random axis (the default pipeline, no correction).
nlohmann::json JitteredCamera(const std::vector<Scene>& scenes, std::uint64_t seed) {
  const perception::PerceptionPipeline pipeline;
  perception::PerceptionContext context = pipeline.AllocateContext();
  perception::Observation obs = pipeline.AllocateObservation();
  Tally tally;
  models::RandomStream rng(models::HashKeys(seed, 0x717e));
  for (std::size_t s = 0; s < scenes.size(); ++s) {
    if (!scenes[s].published) continue;
    const Eigen::Vector3d shift_m(rng.Uniform(-0.003, 0.003), rng.Uniform(-0.003, 0.003), rng.Uniform(-0.003, 0.003));
    const Eigen::Vector3d axis = Eigen::Vector3d(rng.Normal(), rng.Normal(), rng.Normal()).normalized();
    const Eigen::AngleAxisd turn(rng.Uniform(-0.3, 0.3) * models::kRadPerDeg, axis);
    sim_hil::RgbdFrame frame;
    context.tracker = {};
    pipeline.Perceive(DisplacedFrame(scenes[s], turn, shift_m, 15485863 * s + 11, &frame), {}, &context, &obs);
    Score(obs, scenes[s].truth, true, &tally);
  }
  return {{"pos_err_mm_median_jittered", Median(tally.pos_mm)},
          {"pos_err_mm_p90_jittered", Percentile(tally.pos_mm, 90)},
          {"detection_f1_jittered", tally.F1()}};
}

// Flush neighbours of one colour in a scene (gap <= 2 mm at true dimensions): the pairs a
// segmentation by colour and height must still tell apart.
std::vector<std::pair<int, int>> FlushSameColourPairs(const sim_hil::Scenario& scenario,
                                                      const models::PlanarWorld& truth) {
  std::vector<std::pair<int, int>> pairs;
  const int n = truth.state.num_objects;
  for (int a = 0; a < n; ++a) {
    for (int b = a + 1; b < n; ++b) {
      const sim_hil::SceneObject &oa = scenario.objects[static_cast<std::size_t>(a)],
                                 &ob = scenario.objects[static_cast<std::size_t>(b)];
      if ((oa.rgb - ob.rgb).cwiseAbs().maxCoeff() > 1e-6) continue;
      const double gap_m = -models::FootprintOverlapDepth(models::WorldFootprint(truth.scene, truth.state, a),
                                                          models::WorldFootprint(truth.scene, truth.state, b));
      if (gap_m <= 0.002) pairs.emplace_back(a, b);
    }
  }
  return pairs;
}

// The estimate that covers most of both objects of a pair (the pair read as one object), or -1.
int ReadAsOne(const perception::Observation& obs, const models::PlanarWorld& truth, std::pair<int, int> pair) {
  const models::Footprint a = models::WorldFootprint(truth.scene, truth.state, pair.first);
  const models::Footprint b = models::WorldFootprint(truth.scene, truth.state, pair.second);
  for (int i = 0; i < obs.num_objects; ++i) {
    const models::Footprint e = models::WorldFootprint(obs.world.scene, obs.world.state, i);
    if (CoveredFraction(a, e) >= 0.5 && CoveredFraction(b, e) >= 0.5) return i;
  }
  return -1;
}

// Dense flush packs with depth noise: detection, target and how often two flush neighbours of one
// colour are read as one object, with `config`; keys prefixed by `prefix` ("dense_").
nlohmann::json DensePacks(const PerceptionBenchOptions& opt, const perception::PerceptionConfig& config,
                          const std::string& prefix) {
  const perception::PerceptionPipeline pipeline(config);
  perception::PerceptionContext context = pipeline.AllocateContext();
  perception::Observation obs = pipeline.AllocateObservation();
  Tally tally;
  int pairs = 0, merged = 0;
  const std::uint64_t first_seed = opt.dense_development ? 0 : 10000;
  for (int k = 0; k < opt.dense_scenes; ++k) {
    const sim_hil::Scenario scenario = sim_hil::GenerateDensePack(first_seed + static_cast<std::uint64_t>(k));
    std::vector<sim_hil::ObjectPose> poses;
    for (const sim_hil::SceneObject& o : scenario.objects) {
      poses.push_back({o.p_W, sim_hil::QuaternionFromRpy(o.rpy_rad), o.rpy_rad.z()});
    }
    const models::PlanarWorld truth = sim_hil::PlanarFromScenario(scenario);
    sim_hil::CameraConfig camera;
    camera.noise.enabled = true;
    camera.noise.seed = 7907 * static_cast<std::uint64_t>(k) + 3;
    const sim_hil::RgbdFrame frame = sim_hil::SceneRenderer(camera).RenderRgbd(sim_hil::RenderBodies(scenario, poses));
    context.tracker = {};
    pipeline.Perceive(PerceptionInput(frame), {}, &context, &obs);
    const int tp = Score(obs, truth, true, &tally);
    std::string merges;
    for (const std::pair<int, int>& pair : FlushSameColourPairs(scenario, truth)) {
      ++pairs;
      const int one = ReadAsOne(obs, truth, pair);
      if (one < 0) continue;
      ++merged;
      // Appended piece by piece (GCC 12 warns falsely about a chain of + on std::string).
      merges.append(" ").append(
          models::ShapeClassName(truth.scene.objects[static_cast<std::size_t>(pair.first)].shape_class));
      merges.append("+").append(
          models::ShapeClassName(truth.scene.objects[static_cast<std::size_t>(pair.second)].shape_class));
      merges.append("=").append(
          models::ShapeClassName(obs.world.scene.objects[static_cast<std::size_t>(one)].shape_class));
    }
    if (opt.verbose) {
      std::printf("  %s%-14s %2d objects, %2d found, %d extra, target %s, merged:%s\n", prefix.c_str(),
                  scenario.source.c_str(), truth.state.num_objects, tp, obs.num_objects - tp,
                  obs.target_status == perception::TargetStatus::kFound ? "found" : "NOT FOUND",
                  merges.empty() ? " none" : merges.c_str());
    }
  }
  return {
      {prefix + "suite", opt.dense_development ? "development (seeds from 0)" : "report (seeds from 10000)"},
      {prefix + "frames", tally.frames},
      {prefix + "detection_f1", tally.F1()},
      {prefix + "detection_precision", tally.Precision()},
      {prefix + "detection_recall", tally.Recall()},
      {prefix + "pos_err_mm_median", Median(tally.pos_mm)},
      {prefix + "target_accuracy", tally.frames > 0 ? static_cast<double>(tally.target_correct) / tally.frames : 0.0},
      {prefix + "flush_same_colour_pairs", pairs},
      {prefix + "merged_fraction", pairs > 0 ? static_cast<double>(merged) / pairs : 0.0}};
}

// The published scenes with the depth off as an uncalibrated camera's is: scaled by 1% and
// offset by 3 mm (noisy frames), without and with the table-plane correction.
nlohmann::json DepthErrors(const std::vector<Scene>& scenes) {
  constexpr double kScale = 1.01, kOffset_m = 0.003;
  PlainAndCorrected p;
  for (std::size_t s = 0; s < scenes.size(); ++s) {
    if (!scenes[s].published) continue;
    sim_hil::CameraConfig camera;
    camera.noise.enabled = true;
    camera.noise.seed = 32452843 * s + 7;
    const sim_hil::RgbdFrame frame = sim_hil::SceneRenderer(camera).RenderRgbd(scenes[s].bodies);
    perception::RgbdInput input = PerceptionInput(frame);
    cv::Mat depth;
    frame.depth.convertTo(depth, CV_16UC1, kScale, kOffset_m / camera.model.depth_unit_m);
    depth.setTo(0, frame.depth == 0);  // holes stay holes
    input.depth = depth;
    p.Perceive(input, scenes[s].truth);
  }
  return {{"depth_error_pos_err_mm_median", Median(p.plain_tally.pos_mm)},
          {"depth_error_pos_err_mm_median_corrected", Median(p.corrected_tally.pos_mm)},
          {"depth_error_detection_f1", p.plain_tally.F1()},
          {"depth_error_detection_f1_corrected", p.corrected_tally.F1()}};
}

// The published scenes drawn from the published block meshes instead of the library's prisms,
// seen with depth noise, colour noise and a lamp's falloff towards the corners (default pipeline).
nlohmann::json MeshRenders(const std::vector<Scene>& scenes) {
  const perception::PerceptionPipeline pipeline;
  perception::PerceptionContext context = pipeline.AllocateContext();
  perception::Observation obs = pipeline.AllocateObservation();
  Tally tally;
  for (std::size_t s = 0; s < scenes.size(); ++s) {
    if (!scenes[s].published) continue;
    sim_hil::CameraConfig camera;
    camera.noise.enabled = true;
    camera.noise.seed = 49979687 * s + 3;
    camera.colour_noise.enabled = true;
    camera.colour_noise.seed = camera.noise.seed;
    const sim_hil::RgbdFrame frame = sim_hil::SceneRenderer(camera).RenderRgbd(scenes[s].mesh_bodies);
    context.tracker = {};
    pipeline.Perceive(PerceptionInput(frame), {}, &context, &obs);
    Score(obs, scenes[s].truth, true, &tally);
  }
  return {{"mesh_detection_f1", tally.F1()},
          {"mesh_pos_err_mm_median", Median(tally.pos_mm)},
          {"mesh_pos_err_mm_p90", Percentile(tally.pos_mm, 90)},
          {"mesh_rot_err_deg_median", Median(tally.rot_deg)},
          {"mesh_shape_class_accuracy",
           tally.class_total > 0 ? static_cast<double>(tally.class_correct) / tally.class_total : 0.0},
          {"mesh_target_accuracy", tally.frames > 0 ? static_cast<double>(tally.target_correct) / tally.frames : 0.0}};
}

// A prism whose cross-section is in no library: a convex polygon of 5 to 9 vertices or an L of
// two boxes, 30 to 70 mm across, in its body frame.
models::Footprint RandomUnknownCrossSection(models::RandomStream* rng) {
  if (rng->Below(2) == 0) {
    std::array<Vec2, 9> v{};
    const int n = 5 + static_cast<int>(rng->Below(5));
    const double radius_m = rng->Uniform(0.015, 0.035);
    for (int i = 0; i < n; ++i) {
      const double a = 2.0 * models::kPi * (i + rng->Uniform(-0.3, 0.3)) / n;
      const double r = radius_m * rng->Uniform(0.7, 1.0);
      v[static_cast<std::size_t>(i)] = Vec2(r * std::cos(a), r * std::sin(a));
    }
    return models::Footprint(models::ConvexPolygon::Hull({v.data(), static_cast<std::size_t>(n)}));
  }
  // An L: a long bar and a foot on one end, touching.
  const double bar_half_x = rng->Uniform(0.015, 0.035), bar_half_y = rng->Uniform(0.007, 0.012);
  const double foot_half_x = rng->Uniform(0.007, 0.012), foot_half_y = rng->Uniform(0.01, 0.02);
  models::Footprint l(models::ConvexPolygon::Box(Vec2::Zero(), bar_half_x, bar_half_y));
  l.AddPart(
      models::ConvexPolygon::Box(Vec2(bar_half_x - foot_half_x, bar_half_y + foot_half_y), foot_half_x, foot_half_y));
  return l;
}

// Scenes of three objects not in the library, apart from each other (noisy depth): the median
// IoU of each one's perceived footprint with its true one (0 when missed).
nlohmann::json UnknownObjects(std::uint64_t seed) {
  constexpr int kScenes = 40;
  const perception::PerceptionPipeline pipeline;
  perception::PerceptionContext context = pipeline.AllocateContext();
  perception::Observation obs = pipeline.AllocateObservation();
  models::RandomStream rng(models::HashKeys(seed, 0x0b7ec7));
  constexpr std::array<std::array<double, 2>, 3> kSpots = {{{0.40, -0.10}, {0.50, 0.09}, {0.61, -0.04}}};
  std::vector<double> iou;
  for (int k = 0; k < kScenes; ++k) {
    std::vector<sim_hil::RenderBody> bodies;
    std::vector<models::Footprint> truth_W;
    for (const auto& spot : kSpots) {
      sim_hil::RenderBody b;
      b.cross_section_B = RandomUnknownCrossSection(&rng);
      b.height_m = rng.Uniform(0.025, 0.05);
      const models::Pose2 X{spot[0] + rng.Uniform(-0.01, 0.01), spot[1] + rng.Uniform(-0.01, 0.01),
                            rng.Uniform(-models::kPi, models::kPi)};
      b.X_WB.translation() = Eigen::Vector3d(X.x_m, X.y_m, 0.5 * b.height_m);
      b.X_WB.linear() = Eigen::AngleAxisd(X.yaw_rad, Eigen::Vector3d::UnitZ()).toRotationMatrix();
      const auto& c = sim_hil::kPublishedClutterRgb255[rng.Below(sim_hil::kPublishedClutterRgb255.size())];
      b.rgb = Eigen::Vector3d(c[0], c[1], c[2]) / 255.0;
      truth_W.push_back(b.cross_section_B.Transformed(X));
      bodies.push_back(b);
    }
    sim_hil::CameraConfig camera;
    camera.noise.enabled = true;
    camera.noise.seed = 6151 * static_cast<std::uint64_t>(k) + 9;
    const sim_hil::RgbdFrame frame = sim_hil::SceneRenderer(camera).RenderRgbd(bodies);
    context.tracker = {};
    pipeline.Perceive(PerceptionInput(frame), {}, &context, &obs);
    std::vector<models::Footprint> est_W;
    est_W.reserve(static_cast<std::size_t>(obs.num_objects));
    for (int i = 0; i < obs.num_objects; ++i)
      est_W.push_back(models::WorldFootprint(obs.world.scene, obs.world.state, i));
    const IouMatching match = MatchByIou(est_W, truth_W, 0.1);
    for (std::size_t j = 0; j < truth_W.size(); ++j) {
      const int e = match.estimate_of_truth[j];
      iou.push_back(e < 0 ? 0.0 : FootprintIou(est_W[static_cast<std::size_t>(e)], truth_W[j]));
    }
  }
  return {{"unknown_objects", static_cast<int>(iou.size())},
          {"unknown_iou_median", Median(iou)},
          {"unknown_iou_p10", Percentile(iou, 10)}};
}

// The camera calibration from marker frames (calibrate-camera --sim) for five cameras displaced
// by 5 mm and 1 degree in random directions: the worst and the mean error of the result.
nlohmann::json CameraCalibration(std::uint64_t seed) {
  constexpr int kCameras = 5;
  double worst_mm = 0.0, worst_deg = 0.0, sum_mm = 0.0, sum_deg = 0.0;
  for (int k = 0; k < kCameras; ++k) {
    SimCalibrationOptions options;
    options.seed = models::HashKeys(seed, static_cast<std::uint64_t>(k), 0xca1);
    const SimCalibrationResult r = RunSimulatedCameraCalibration(options);
    worst_mm = std::max(worst_mm, r.position_error_mm), worst_deg = std::max(worst_deg, r.rotation_error_deg);
    sum_mm += r.position_error_mm, sum_deg += r.rotation_error_deg;
  }
  return {{"calibration_err_mm", worst_mm},
          {"calibration_err_deg", worst_deg},
          {"calibration_err_mm_mean", sum_mm / kCameras},
          {"calibration_err_deg_mean", sum_deg / kCameras},
          {"calibration_cameras", kCameras}};
}

}  // namespace

nlohmann::json RunPerceptionBench(const PerceptionBenchOptions& opt) {
  for (const std::string& name : opt.only) {
    if (std::find(kPerceptionConditions.begin(), kPerceptionConditions.end(), name) == kPerceptionConditions.end()) {
      throw std::invalid_argument("bench perception: '" + name +
                                  "' is not a condition (published, tilt, jitter, depth, mesh, calibration, dense, "
                                  "unknown, retrieval)");
    }
  }
  auto runs = [&](std::string_view name) {
    return opt.only.empty() || std::find(opt.only.begin(), opt.only.end(), name) != opt.only.end();
  };
  const bool needs_published = runs("published") || runs("tilt") || runs("jitter") || runs("depth") || runs("mesh");
  // Frames: the published scenes settled in the reference world, then random packed scenes.
  const sim_hil::BlockMeshes meshes = sim_hil::BlockMeshes::LoadPublished();
  std::vector<Scene> scenes;
  for (const std::string& suite : needs_published ? opt.suites : std::vector<std::string>{}) {
    for (const auto& file : sim_hil::SuiteFiles(suite)) {
      const sim_hil::ReferenceWorld world(sim_hil::LoadScenario(file));
      scenes.push_back({file.stem().string(), true, sim_hil::ObservePlanar(world), sim_hil::RenderBodies(world),
                        sim_hil::RenderBodies(world, &meshes)});
    }
  }
  for (int s = 0; s < (runs("published") ? opt.random_scenes : 0); ++s) {
    const sim_hil::Scenario scenario = RandomPackedScene(opt.seed * 100003 + static_cast<std::uint64_t>(s));
    std::vector<sim_hil::ObjectPose> poses;
    for (const sim_hil::SceneObject& o : scenario.objects) {
      poses.push_back({o.p_W, sim_hil::QuaternionFromRpy(o.rpy_rad), o.rpy_rad.z()});
    }
    scenes.push_back(
        {scenario.source, false, sim_hil::PlanarFromScenario(scenario), sim_hil::RenderBodies(scenario, poses), {}});
  }

  // One pipeline per segmentation method; the last is the default, which is timed.
  std::vector<perception::PerceptionPipeline> pipelines;
  std::vector<perception::PerceptionContext> contexts;
  std::vector<perception::Observation> observations;
  const std::size_t num_methods = opt.compare_segmentation ? kMethods.size() : 1;
  for (std::size_t m = kMethods.size() - num_methods; m < kMethods.size(); ++m) {
    perception::PerceptionConfig config;
    config.segmentation.method = kMethods[m].method;
    config.split_watershed = kMethods[m].watershed;
    config.split_gap_line = kMethods[m].gap_line;
    pipelines.emplace_back(config);
  }
  for (const auto& p : pipelines)
    contexts.push_back(p.AllocateContext()), observations.push_back(p.AllocateObservation());
  const std::size_t timed = pipelines.size() - 1;

  std::array<Tally, 4> tallies;  // published clean, published noise, random clean, random noise
  std::vector<std::array<Tally, 4>> method_tallies(pipelines.size());
  for (std::size_t s = 0; s < (runs("published") ? scenes.size() : 0); ++s) {
    const Scene& scene = scenes[s];
    for (int noisy = 0; noisy < 2; ++noisy) {
      sim_hil::CameraConfig camera;
      camera.noise.enabled = noisy != 0;
      camera.noise.seed = 7919 * s + 1;
      sim_hil::SceneRenderer renderer(camera);
      const sim_hil::RgbdFrame frame = renderer.RenderRgbd(scene.bodies);
      const perception::RgbdInput input = PerceptionInput(frame);
      const std::size_t cond = (scene.published ? 0 : 2) + static_cast<std::size_t>(noisy);
      for (std::size_t m = 0; m < pipelines.size(); ++m) {
        contexts[m].tracker = {};
        pipelines[m].Perceive(input, {}, &contexts[m], &observations[m]);
        Score(observations[m], scene.truth, false, &method_tallies[m][cond]);
      }
      const perception::Observation& obs = observations[timed];
      const int tp = Score(obs, scene.truth, true, &tallies[cond]);
      for (int r = 0; r < opt.timing_repeats; ++r) {
        perception::Observation& timed_obs = observations[timed];
        pipelines[timed].Perceive(input, {}, &contexts[timed], &timed_obs);
        AddTimes(timed_obs.times, &tallies[cond]);
      }
      if (opt.verbose && (scene.published || tp != scene.truth.state.num_objects || obs.num_objects != tp)) {
        std::printf("  %-18s %-5s %2d objects, %2d found, %d extra, target %s, %.2f ms\n", scene.name.c_str(),
                    noisy ? "noise" : "clean", scene.truth.state.num_objects, tp, obs.num_objects - tp,
                    obs.target_status == perception::TargetStatus::kFound ? "found" : "NOT FOUND",
                    tallies[cond].total_ms.empty() ? 0.0 : tallies[cond].total_ms.back());
      }
    }
  }

  const std::array<const char*, 4> cond_names = {"published_clean", "published_noise", "random_clean", "random_noise"};
  nlohmann::json report = runs("published") ? Figures(tallies[1]) : nlohmann::json::object();
  if (runs("published")) {
    report["scope"] = "headline figures: the 32 published scenes (vft-simple, vft-hard) rendered with depth noise";
    report["frame"] = "640x480, one core, single thread";
  }
  report["actions_delta_vs_ground_truth"] = nullptr;
  if (opt.retrieval_trials > 0 && runs("retrieval")) {
    report["retrieval"] = RetrievalCost(opt);
    report["actions_delta_vs_ground_truth"] = report["retrieval"]["actions_delta"];
  }
  for (std::size_t c = 0; c < (runs("published") ? cond_names.size() : 0); ++c) {
    report["conditions"][cond_names[c]] = Figures(tallies[c]);
  }
  if (runs("tilt")) report.update(TiltedCamera(scenes));
  if (runs("jitter")) report.update(JitteredCamera(scenes, opt.seed));
  if (runs("depth")) report.update(DepthErrors(scenes));
  if (runs("mesh")) report.update(MeshRenders(scenes));
  if (runs("calibration")) report.update(CameraCalibration(opt.seed));
  if (runs("dense") && opt.dense_scenes > 0) {
    report.update(DensePacks(opt, {}, "dense_"));
    // The same packs with the flush-neighbour cues, which are not the default yet (pipeline.hpp).
    report.update(DensePacks(opt, perception::FlushNeighbourSplitting(), "dense_flush_cues_"));
  }
  if (runs("unknown")) report.update(UnknownObjects(opt.seed));
  for (std::size_t m = 0; m < (runs("published") ? pipelines.size() : 0); ++m) {
    const char* name = kMethods[kMethods.size() - pipelines.size() + m].name;
    for (std::size_t c = 0; c < cond_names.size(); ++c) {
      report["segmentation_methods"][name][std::string(cond_names[c]) + "_f1"] = method_tallies[m][c].F1();
    }
  }
  return report;
}

}  // namespace foresight::bench
