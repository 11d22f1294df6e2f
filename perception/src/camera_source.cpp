#include "foresight/perception/camera_source.hpp"

#include <nlohmann/json.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include <algorithm>
#include <chrono>
#include <fstream>
#include <sstream>

namespace foresight::perception {
namespace {

constexpr const char* kDepthSuffix = "_depth.png";
constexpr const char* kRgbSuffix = "_rgb.png";

std::int64_t MonotonicNowNs() {
  return std::chrono::duration_cast<std::chrono::nanoseconds>(std::chrono::steady_clock::now().time_since_epoch())
      .count();
}

double Number(const nlohmann::json& j, const char* key, const std::string& file) {
  if (!j.contains(key) || !j[key].is_number())
    throw CameraError(file + ": field '" + key + "' is missing or not a number");
  return j[key].get<double>();
}

Eigen::Matrix4d Matrix4(const nlohmann::json& j, const std::string& file) {
  const nlohmann::json& X = j.contains("X_WC") ? j["X_WC"] : nlohmann::json();
  if (!X.is_array() || X.size() != 4) throw CameraError(file + ": field 'X_WC' must be a 4x4 array of numbers");
  Eigen::Matrix4d M;
  for (std::size_t r = 0; r < 4; ++r) {
    if (!X[r].is_array() || X[r].size() != 4) {
      throw CameraError(file + ": field 'X_WC' row " + std::to_string(r) + " must hold 4 numbers");
    }
    for (std::size_t c = 0; c < 4; ++c) {
      if (!X[r][c].is_number()) {
        throw CameraError(file + ": field 'X_WC' [" + std::to_string(r) + "][" + std::to_string(c) +
                          "] is not a number");
      }
      M(static_cast<int>(r), static_cast<int>(c)) = X[r][c].get<double>();
    }
  }
  return M;
}

bool EndsWith(const std::string& s, const std::string& suffix) {
  return s.size() > suffix.size() && s.compare(s.size() - suffix.size(), suffix.size(), suffix) == 0;
}

}  // namespace

models::CameraModel LoadCameraJson(const std::filesystem::path& path) {
  const std::string file = path.string();
  std::ifstream in(path);
  if (!in) throw CameraError(file + ": cannot open camera file");
  nlohmann::json j;
  try {
    in >> j;
  } catch (const nlohmann::json::exception& e) {
    throw CameraError(file + ": not JSON: " + e.what());
  }
  if (!j.is_object()) throw CameraError(file + ": expected a JSON object");
  models::CameraModel cam;
  cam.width_px = static_cast<int>(Number(j, "width_px", file));
  cam.height_px = static_cast<int>(Number(j, "height_px", file));
  cam.fx_px = Number(j, "fx_px", file);
  cam.fy_px = Number(j, "fy_px", file);
  cam.cx_px = Number(j, "cx_px", file);
  cam.cy_px = Number(j, "cy_px", file);
  cam.depth_unit_m = Number(j, "depth_unit_m", file);
  cam.X_WC.matrix() = Matrix4(j, file);
  // The same checks the pipeline applies to every frame, once, where the file can be named.
  Message problem;
  if (!CheckCamera(cam, &problem)) throw CameraError(file + ": " + std::string(problem.view()));
  return cam;
}

std::string CameraJson(const models::CameraModel& camera) {
  nlohmann::json pose = nlohmann::json::array();
  const Eigen::Matrix4d X = camera.X_WC.matrix();
  for (int r = 0; r < 4; ++r) pose.push_back({X(r, 0), X(r, 1), X(r, 2), X(r, 3)});
  const nlohmann::json j = {{"width_px", camera.width_px},
                            {"height_px", camera.height_px},
                            {"fx_px", camera.fx_px},
                            {"fy_px", camera.fy_px},
                            {"cx_px", camera.cx_px},
                            {"cy_px", camera.cy_px},
                            {"depth_unit_m", camera.depth_unit_m},
                            {"X_WC", pose}};
  return j.dump(2) + "\n";
}

ReplayCameraSource::ReplayCameraSource(const std::filesystem::path& dir, const ReplayOptions& options)
    : dir_(dir), options_(options), name_("replay:" + dir.string()) {
  if (!std::filesystem::is_directory(dir)) throw CameraError(name_ + ": not a directory");
  camera_ = LoadCameraJson(dir / "camera.json");
  for (const auto& entry : std::filesystem::directory_iterator(dir)) {
    const std::string file = entry.path().filename().string();
    if (EndsWith(file, kDepthSuffix)) stems_.push_back(file.substr(0, file.size() - std::string(kDepthSuffix).size()));
  }
  std::sort(stems_.begin(), stems_.end());
  if (stems_.empty()) throw CameraError(name_ + ": no frames (<stem>" + kDepthSuffix + " files)");
}

bool ReplayCameraSource::Grab(CameraFrame* frame) {
  const std::int64_t now_ns = MonotonicNowNs();
  if (sequence_ > 0 && now_ns - last_ns_ < options_.period_ns) return false;
  if (next_ == stems_.size()) {
    if (!options_.loop) return false;
    next_ = 0;
  }
  const std::string stem = stems_[next_++];
  const std::filesystem::path depth_path = dir_ / (stem + kDepthSuffix), rgb_path = dir_ / (stem + kRgbSuffix);
  cv::Mat depth = cv::imread(depth_path.string(), cv::IMREAD_UNCHANGED);
  if (depth.empty()) throw CameraError(name_ + ": " + depth_path.filename().string() + ": cannot read the depth image");
  if (depth.type() != CV_16UC1) {
    throw CameraError(name_ + ": " + depth_path.filename().string() + ": expected a 16-bit single-channel PNG");
  }
  frame->input.rgb.release();
  if (std::filesystem::exists(rgb_path)) {
    const cv::Mat bgr = cv::imread(rgb_path.string(), cv::IMREAD_COLOR);
    if (bgr.empty()) throw CameraError(name_ + ": " + rgb_path.filename().string() + ": cannot read the colour image");
    cv::cvtColor(bgr, frame->input.rgb, cv::COLOR_BGR2RGB);
  }
  // The size against camera.json is the pipeline's check (CheckFrame), reported per frame there.
  frame->input.depth = depth;
  frame->input.camera = camera_;
  frame->capture_ns = now_ns;
  frame->sequence = ++sequence_;
  last_ns_ = now_ns;
  return true;
}

}  // namespace foresight::perception
