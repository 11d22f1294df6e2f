// foresight perceive: run perception on one frame (rendered from a scene, or a saved depth and
// colour PNG pair with its camera file) and write an overlay picture and the estimate as JSON.
#include <cstdio>
#include <memory>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "cli_util.hpp"
#include "commands.hpp"
#include "foresight/bench/perception_bench.hpp"
#include "foresight/perception/camera_source.hpp"
#include "foresight/perception/overlay.hpp"
#include "foresight/perception/pipeline.hpp"
#include "foresight/sim_hil/ground_truth.hpp"
#include "foresight/sim_hil/scene_view.hpp"
#include "foresight/sim_hil/suites.hpp"
#include "snapshot.hpp"

namespace foresight::apps {
namespace {

struct PerceiveOptions {
  std::string scenario;
  std::optional<std::uint64_t> seed;
  bool depth_noise = false;
  std::string depth, rgb, camera;
  std::string out;
  std::optional<double> collision_margin_mm;
};

cv::Mat ReadImage(const std::string& path, int flags, const char* what) {
  cv::Mat image = cv::imread(path, flags);
  if (image.empty()) throw CommandError(path + ": cannot read " + std::string(what) + " image");
  return image;
}

nlohmann::json EstimateJson(const perception::Observation& obs) {
  static constexpr const char* kStatus[] = {"ok", "degraded", "invalid input"};
  static constexpr const char* kTarget[] = {"found", "not found", "ambiguous"};
  nlohmann::json objects = nlohmann::json::array();
  for (int i = 0; i < obs.num_objects; ++i) {
    const perception::ObjectEstimate& o = obs.objects[static_cast<std::size_t>(i)];
    const models::Pose2& X = obs.world.state.pose(i);
    nlohmann::json parts = nlohmann::json::array();
    for (const models::ConvexPolygon& part : models::WorldFootprint(obs.world.scene, obs.world.state, i).parts()) {
      nlohmann::json poly = nlohmann::json::array();
      for (const models::Vec2& v : part.vertices()) poly.push_back({v.x(), v.y()});
      parts.push_back(poly);
    }
    objects.push_back({{"index", i},
                       {"track_id", o.track_id},
                       {"shape", models::ShapeClassName(o.fit.shape_class)},
                       {"target", i == obs.world.scene.target},
                       {"x", X.x_m},
                       {"y", X.y_m},
                       {"yaw", X.yaw_rad},
                       {"height", o.fit.height_m},
                       {"confidence", o.confidence},
                       {"match_iou", o.fit.match_iou},
                       {"target_score", o.target_score},
                       {"truncated", o.fit.truncated},
                       {"footprint_W", parts}});
  }
  const perception::StageTimes& t = obs.times;
  return {{"frame", "world: robot base, z up; metres, radians"},
          {"status", kStatus[static_cast<int>(obs.status)]},
          {"target_status", kTarget[static_cast<int>(obs.target_status)]},
          {"message", std::string(obs.message.view())},
          {"target", obs.world.scene.target},
          {"objects", objects},
          {"times_ms",
           {{"point_cloud", t.point_cloud_ms},
            {"table_plane", t.table_plane_ms},
            {"heightmap", t.heightmap_ms},
            {"foreground", t.foreground_ms},
            {"segmentation", t.segmentation_ms},
            {"instance_fit", t.fit_ms},
            {"tracking", t.tracking_ms},
            {"target", t.target_ms},
            {"total", t.total_ms}}}};
}

void RunPerceive(const PerceiveOptions& opt) {
  // The frame: rendered from the settled scene, or read from files.
  perception::RgbdInput input;
  nlohmann::json truth;
  sim_hil::RgbdFrame frame;
  if (!opt.scenario.empty()) {
    std::optional<sim_hil::Perturbation> perturbation;
    if (opt.seed) perturbation = sim_hil::Perturbation{*opt.seed};
    sim_hil::WorldConfig world_config;
    world_config.collision_margin_m =
        CollisionMargin_m(opt.collision_margin_mm, sim_hil::DefaultCollisionMarginForFile_m(opt.scenario));
    const sim_hil::ReferenceWorld world(sim_hil::LoadScenario(opt.scenario), world_config, perturbation);
    sim_hil::CameraConfig camera;
    camera.noise.enabled = opt.depth_noise;
    camera.noise.seed = opt.seed.value_or(0);
    sim_hil::SceneRenderer renderer(camera);
    frame = renderer.RenderRgbd(sim_hil::RenderBodies(world));
    input = bench::PerceptionInput(frame);
    truth = PosesJson(world);
  } else {
    if (opt.depth.empty() || opt.camera.empty())
      throw CommandError("perceive: give --scenario, or --depth and --camera (and --rgb)");
    try {
      input.camera = perception::LoadCameraJson(opt.camera);
    } catch (const perception::CameraError& e) {
      throw CommandError(e.what());
    }
    input.depth = ReadImage(opt.depth, cv::IMREAD_UNCHANGED, "depth");
    if (!opt.rgb.empty()) cv::cvtColor(ReadImage(opt.rgb, cv::IMREAD_COLOR, "colour"), input.rgb, cv::COLOR_BGR2RGB);
  }

  perception::PerceptionConfig config;
  config.camera.width_px = input.camera.width_px;
  config.camera.height_px = input.camera.height_px;
  perception::PerceptionObserver observer(config);
  const perception::Observation& obs = observer.Observe(input);

  const std::filesystem::path out(opt.out);
  MakeDirectory(out);
  sim_hil::WritePng((out / "overlay.png").string(), perception::DrawObservation(input, obs));
  sim_hil::WritePng((out / "instances.png").string(), perception::DrawInstances(observer.context()));
  nlohmann::json estimate = EstimateJson(obs);
  if (!truth.is_null()) estimate["ground_truth"] = truth;
  WriteJson(out / "estimate.json", estimate);
  std::printf("%s: %s, target %s, %d objects, %.2f ms", opt.scenario.empty() ? opt.depth.c_str() : opt.scenario.c_str(),
              estimate["status"].get<std::string>().c_str(), estimate["target_status"].get<std::string>().c_str(),
              obs.num_objects, obs.times.total_ms);
  std::printf("%s%s\nwrote overlay.png, instances.png (top-down) and estimate.json in %s\n",
              obs.message.empty() ? "" : ": ", std::string(obs.message.view()).c_str(), out.c_str());
  for (int i = 0; i < obs.num_objects; ++i) {
    const perception::ObjectEstimate& o = obs.objects[static_cast<std::size_t>(i)];
    const models::Pose2& X = obs.world.state.pose(i);
    std::printf("  %2d %-13s at (%.4f, %.4f) yaw %7.2f deg, height %.1f mm, confidence %.2f%s\n", o.track_id,
                models::ShapeClassName(o.fit.shape_class), X.x_m, X.y_m, X.yaw_rad * 180.0 / models::kPi,
                1000.0 * o.fit.height_m, o.confidence, i == obs.world.scene.target ? "  TARGET" : "");
  }
}

}  // namespace

void RegisterPerceive(CLI::App& app) {
  auto opt = std::make_shared<PerceiveOptions>();
  CLI::App* sub = app.add_subcommand("perceive",
                                     "Perceive one frame: objects, footprints, poses and the target; writes "
                                     "overlay.png, instances.png and estimate.json");
  sub->add_option("--scenario", opt->scenario, "Render this scene (settled in the reference world)")
      ->check(CLI::ExistingFile);
  sub->add_option("--seed", opt->seed, "With --scenario: perturb start poses (as a trial) and seed the depth noise");
  sub->add_flag("--depth-noise", opt->depth_noise, "With --scenario: add the D435-like depth noise and holes");
  sub->add_option("--depth", opt->depth, "Saved depth image (16-bit PNG in depth_unit_m counts, as depth_z16.png)")
      ->check(CLI::ExistingFile);
  sub->add_option("--rgb", opt->rgb, "Saved colour image (PNG, as rgb.png)")->check(CLI::ExistingFile);
  sub->add_option("--camera", opt->camera, "Camera file (camera.json as `foresight sim` writes it)")
      ->check(CLI::ExistingFile);
  sub->add_option("--out", opt->out, "Output folder")->required();
  AddCollisionMarginOption(sub, &opt->collision_margin_mm);
  sub->callback([opt]() { RunPerceive(*opt); });
}

}  // namespace foresight::apps
