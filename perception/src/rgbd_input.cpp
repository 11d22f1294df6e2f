#include "foresight/perception/rgbd_input.hpp"

#include <cmath>
#include <cstdarg>
#include <cstdio>

namespace foresight::perception {
namespace {

// "16UC1"-style name of a cv::Mat type, without allocating (cv::typeToString allocates).
struct TypeName {
  char text[16];
};
TypeName NameOf(int type) {
  static constexpr const char* kDepths[] = {"8U", "8S", "16U", "16S", "32S", "32F", "64F", "16F"};
  TypeName n{};
  std::snprintf(n.text, sizeof n.text, "%sC%d", kDepths[CV_MAT_DEPTH(type)], CV_MAT_CN(type));
  return n;
}

bool FinitePositive(double v) { return std::isfinite(v) && v > 0.0; }

}  // namespace

void Message::Set(const char* format, ...) {
  std::va_list args;
  va_start(args, format);
  const int n = std::vsnprintf(text_.data(), text_.size(), format, args);
  va_end(args);
  length_ = n < 0 ? 0 : std::min(static_cast<std::size_t>(n), text_.size() - 1);
}

bool CheckCamera(const models::CameraModel& camera, Message* error) {
  // One check per field, in declaration order, so the first problem is reported.
  if (camera.width_px <= 0 || camera.height_px <= 0) {
    error->Set("camera: image size is %dx%d, expected a positive width and height", camera.width_px, camera.height_px);
    return false;
  }
  const struct {
    const char* name;
    double value;
    bool positive;
  } fields[] = {{"fx_px", camera.fx_px, true},
                {"fy_px", camera.fy_px, true},
                {"cx_px", camera.cx_px, false},
                {"cy_px", camera.cy_px, false},
                {"depth_unit_m", camera.depth_unit_m, true}};
  for (const auto& f : fields) {
    if (f.positive ? !FinitePositive(f.value) : !std::isfinite(f.value)) {
      error->Set("camera: %s is %g, expected a finite value%s", f.name, f.value, f.positive ? " > 0" : "");
      return false;
    }
  }
  const Eigen::Matrix4d X = camera.X_WC.matrix();
  const Eigen::Matrix3d R = X.topLeftCorner<3, 3>();
  const bool finite = X.allFinite();
  if (!finite || (R.transpose() * R - Eigen::Matrix3d::Identity()).norm() > 1e-6 ||
      std::abs(R.determinant() - 1.0) > 1e-6) {
    error->Set("camera: X_WC is not a finite rigid transform (%s)",
               finite ? "rotation part not orthonormal with determinant +1" : "NaN or inf");
    return false;
  }
  return true;
}

bool CheckFrame(const RgbdInput& input, int width_px, int height_px, Message* error) {
  // Depth: present, of a supported type, of the configured size; then colour; then the camera.
  if (input.depth.empty()) {
    error->Set("depth: image is empty (missing frame)");
    return false;
  }
  if (input.depth.type() != CV_16UC1 && input.depth.type() != CV_32FC1) {
    error->Set("depth: type is %s, expected 16UC1 (Z16 counts) or 32FC1 (metres)", NameOf(input.depth.type()).text);
    return false;
  }
  if (input.depth.cols != width_px || input.depth.rows != height_px) {
    error->Set("depth: size is %dx%d, expected %dx%d (configured camera)", input.depth.cols, input.depth.rows, width_px,
               height_px);
    return false;
  }
  if (!input.rgb.empty()) {
    if (input.rgb.type() != CV_8UC3) {
      error->Set("rgb: type is %s, expected 8UC3 (R, G, B)", NameOf(input.rgb.type()).text);
      return false;
    }
    if (input.rgb.cols != input.depth.cols || input.rgb.rows != input.depth.rows) {
      error->Set("rgb: size is %dx%d, expected %dx%d (the depth image's)", input.rgb.cols, input.rgb.rows,
                 input.depth.cols, input.depth.rows);
      return false;
    }
  }
  if (!CheckCamera(input.camera, error)) return false;
  if (input.camera.width_px != width_px || input.camera.height_px != height_px) {
    error->Set("camera: image size is %dx%d, expected %dx%d (configured camera)", input.camera.width_px,
               input.camera.height_px, width_px, height_px);
    return false;
  }
  return true;
}

}  // namespace foresight::perception
