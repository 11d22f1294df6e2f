// foresight calibrate-camera: the camera's pose from a marker plate the arm held at known points,
// written as camera.json (perception/camera_calibration.hpp).
#include "commands.hpp"

#include "foresight/bench/camera_calibration_sim.hpp"
#include "foresight/perception/camera_calibration.hpp"
#include "foresight/perception/camera_source.hpp"

#include <nlohmann/json.hpp>
#include <opencv2/imgcodecs.hpp>

#include <cstdio>
#include <filesystem>
#include <fstream>
#include <memory>
#include <string>
#include <vector>

namespace foresight::apps {
namespace {

struct Options {
  bool sim = false;
  bench::SimCalibrationOptions sim_options;
  std::string frames, points;  // real frames: DIR with camera.json and <stem>_depth.png; JSON {stem: [x, y, z]}
  std::string out = "camera.json";
  std::string write_frames;  // with --sim: the marker frames as --frames and --points read them
};

void PrintFit(const perception::CameraPoseFit& fit, int points) {
  std::printf("calibrate-camera: %d points, residual rms %.2f mm, max %.2f mm, depth scale %.4f\n", points,
              1e3 * fit.rms_residual_m, 1e3 * fit.max_residual_m, fit.depth_scale);
}

void Write(const models::CameraModel& camera, const std::string& path) {
  std::ofstream out(path);
  if (!out) throw CommandError(path + ": cannot open for writing");
  out << perception::CameraJson(camera);
  if (!out) throw CommandError(path + ": write failed");
  std::printf("wrote %s\n", path.c_str());
}

// The marker's known points W, by frame stem, from a JSON object {"stem": [x, y, z], ...}.
std::vector<std::pair<std::string, Eigen::Vector3d>> ReadPoints(const std::string& path) {
  std::ifstream in(path);
  if (!in) throw CommandError(path + ": cannot open the marker points");
  nlohmann::json j;
  try {
    j = nlohmann::json::parse(in);
  } catch (const nlohmann::json::parse_error& e) {
    throw CommandError(path + ": " + e.what());
  }
  if (!j.is_object()) throw CommandError(path + ": expected {\"<frame stem>\": [x, y, z], ...}");
  std::vector<std::pair<std::string, Eigen::Vector3d>> points;
  for (const auto& [stem, p] : j.items()) {
    if (!p.is_array() || p.size() != 3 || !p[0].is_number() || !p[1].is_number() || !p[2].is_number()) {
      throw CommandError(std::string(path).append(": ").append(stem).append(": expected [x, y, z] in metres"));
    }
    points.emplace_back(stem, Eigen::Vector3d(p[0].get<double>(), p[1].get<double>(), p[2].get<double>()));
  }
  return points;
}

void CalibrateFromFrames(const Options& opt) {
  const std::filesystem::path dir(opt.frames);
  const models::CameraModel configured = perception::LoadCameraJson(dir / "camera.json");
  std::vector<Eigen::Vector3d> p_C, p_W;
  for (const auto& [stem, top_W] : ReadPoints(opt.points)) {
    const std::string file = (dir / (stem + "_depth.png")).string();
    const cv::Mat depth = cv::imread(file, cv::IMREAD_UNCHANGED);
    if (depth.empty()) throw CommandError(file + ": cannot read the depth image");
    p_C.push_back(perception::FindMarker({depth, {}, configured}, file));
    p_W.push_back(top_W);
  }
  const perception::CameraPoseFit fit = perception::FitCameraPose(p_C, p_W);
  PrintFit(fit, static_cast<int>(p_W.size()));
  models::CameraModel calibrated = configured;
  calibrated.X_WC = fit.X_WC;
  Write(calibrated, opt.out);
}

// The simulated marker frames in the --frames layout, with the configured camera and the points.
void WriteFrames(const bench::SimCalibrationResult& r, const std::string& dir) {
  std::filesystem::create_directories(dir);
  Write(r.configured, (std::filesystem::path(dir) / "camera.json").string());
  nlohmann::json points;
  for (std::size_t i = 0; i < r.depth_frames.size(); ++i) {
    const std::string stem = "marker" + std::to_string(i);
    const std::string file = (std::filesystem::path(dir) / (stem + "_depth.png")).string();
    if (!cv::imwrite(file, r.depth_frames[i])) throw CommandError(file + ": cannot write");
    const Eigen::Vector3d& p = r.marker_top_W[i];
    points[stem] = {p.x(), p.y(), p.z()};
  }
  const std::string path = (std::filesystem::path(dir) / "points.json").string();
  std::ofstream out(path);
  out << points.dump(2) << "\n";
  if (!out) throw CommandError(path + ": write failed");
}

void CalibrateInSimulation(const Options& opt) {
  const bench::SimCalibrationResult r = bench::RunSimulatedCameraCalibration(opt.sim_options);
  std::printf("calibrate-camera (simulated): the true camera is %.1f mm and %.2f deg off the configured one\n",
              r.configured_position_error_mm, r.configured_rotation_error_deg);
  PrintFit(r.fit, r.points);
  std::printf("calibrate-camera: calibrated camera %.2f mm and %.3f deg off the true one\n", r.position_error_mm,
              r.rotation_error_deg);
  Write(r.estimated, opt.out);
  if (!opt.write_frames.empty()) WriteFrames(r, opt.write_frames);
}

}  // namespace

void RegisterCalibrateCamera(CLI::App& app) {
  auto opt = std::make_shared<Options>();
  CLI::App* sub = app.add_subcommand(
      "calibrate-camera",
      "Estimate the camera's pose from depth frames of a marker plate held by the arm at known points, "
      "and write camera.json");
  sub->add_option("--frames", opt->frames, "Folder with camera.json (intrinsics) and <stem>_depth.png frames");
  sub->add_option("--points", opt->points, "JSON {\"<stem>\": [x, y, z]}: the plate's top centre in W, metres");
  sub->add_flag("--sim", opt->sim, "Simulate: the reference camera displaced on its mount, nine marker frames");
  sub->add_option("--offset-mm", opt->sim_options.offset_mm, "With --sim: the true camera's displacement")
      ->check(CLI::Range(0.0, 100.0))
      ->capture_default_str();
  sub->add_option("--tilt-deg", opt->sim_options.tilt_deg, "With --sim: the true camera's turn")
      ->check(CLI::Range(0.0, 10.0))
      ->capture_default_str();
  sub->add_option("--seed", opt->sim_options.seed, "With --sim: directions and depth noise")->capture_default_str();
  sub->add_option("--out", opt->out, "camera.json to write")->capture_default_str();
  sub->add_option("--write-frames", opt->write_frames,
                  "With --sim: also write the marker frames, camera.json and points.json into this folder");
  sub->callback([opt]() {
    if (opt->sim == !opt->frames.empty()) throw CommandError("calibrate-camera: give either --sim or --frames");
    if (!opt->frames.empty() && opt->points.empty()) throw CommandError("calibrate-camera: --frames needs --points");
    try {
      opt->sim ? CalibrateInSimulation(*opt) : CalibrateFromFrames(*opt);
    } catch (const perception::CalibrationError& e) {
      throw CommandError(std::string("calibrate-camera: ") + e.what());
    }
  });
}

}  // namespace foresight::apps
