#include "foresight/perception/overlay.hpp"

#include <cmath>
#include <cstdio>
#include <opencv2/imgproc.hpp>
#include <string>

namespace foresight::perception {
namespace {

const char* StatusName(FrameStatus s) {
  switch (s) {
    case FrameStatus::kOk:
      return "ok";
    case FrameStatus::kDegraded:
      return "degraded";
    case FrameStatus::kInvalidInput:
      return "invalid input";
  }
  return "?";
}

const char* TargetName(TargetStatus s) {
  switch (s) {
    case TargetStatus::kFound:
      return "found";
    case TargetStatus::kNotFound:
      return "not found";
    case TargetStatus::kAmbiguous:
      return "ambiguous";
  }
  return "?";
}

}  // namespace

cv::Mat DrawObservation(const RgbdInput& input, const Observation& obs) {
  // Background: the colour image, else the depth stretched to grey.
  cv::Mat image;
  if (!input.rgb.empty() && input.rgb.type() == CV_8UC3) {
    image = input.rgb.clone();
  } else if (!input.depth.empty()) {
    cv::Mat grey;
    cv::normalize(input.depth, grey, 0, 255, cv::NORM_MINMAX, CV_8UC1);
    cv::cvtColor(grey, image, cv::COLOR_GRAY2RGB);
  } else {
    image = cv::Mat(input.camera.height_px > 0 ? input.camera.height_px : 480,
                    input.camera.width_px > 0 ? input.camera.width_px : 640, CV_8UC3, cv::Scalar(0, 0, 0));
  }
  const models::CameraModel& cam = input.camera;
  const Eigen::Isometry3d X_CW = cam.X_WC.inverse();
  auto project = [&](const models::Vec2& p_W, double z_W) {
    const Eigen::Vector3d p_C = X_CW * Eigen::Vector3d(p_W.x(), p_W.y(), z_W);
    const double z = std::max(p_C.z(), 1e-6);
    return cv::Point(static_cast<int>(std::lround(cam.fx_px * p_C.x() / z + cam.cx_px)),
                     static_cast<int>(std::lround(cam.fy_px * p_C.y() / z + cam.cy_px)));
  };
  // Objects: outline at the top, frame axes, label.
  for (int i = 0; i < obs.num_objects; ++i) {
    const ObjectEstimate& o = obs.objects[static_cast<std::size_t>(i)];
    const models::Pose2& X = obs.world.state.pose(i);
    const bool target = i == obs.world.scene.target;
    const cv::Scalar colour = target ? cv::Scalar(255, 255, 255) : cv::Scalar(20, 20, 20);
    const double z = o.fit.height_m;
    for (const models::ConvexPolygon& part : o.fit.footprint_O.parts()) {
      for (int k = 0; k < part.size(); ++k) {
        cv::line(image, project(X.Apply(part[k]), z), project(X.Apply(part[(k + 1) % part.size()]), z), colour,
                 target ? 2 : 1, cv::LINE_AA);
      }
    }
    const cv::Point origin = project(X.Translation(), z);
    cv::line(image, origin, project(X.Apply({0.015, 0.0}), z), cv::Scalar(220, 30, 30), 1, cv::LINE_AA);
    cv::line(image, origin, project(X.Apply({0.0, 0.015}), z), cv::Scalar(30, 200, 30), 1, cv::LINE_AA);
    char label[64];
    std::snprintf(label, sizeof label, "%s%d %s %.2f", target ? "TARGET " : "", o.track_id,
                  models::ShapeClassName(o.fit.shape_class), o.confidence);
    cv::putText(image, label, origin + cv::Point(4, -4), cv::FONT_HERSHEY_PLAIN, 0.8, colour, 1, cv::LINE_AA);
  }
  char status[320];
  std::snprintf(status, sizeof status, "%s, target %s, %d objects, %.2f ms", StatusName(obs.status),
                TargetName(obs.target_status), obs.num_objects, obs.times.total_ms);
  cv::putText(image, status, {8, 18}, cv::FONT_HERSHEY_PLAIN, 1.0, cv::Scalar(255, 255, 0), 1, cv::LINE_AA);
  if (!obs.message.empty()) {
    cv::putText(image, std::string(obs.message.view()).substr(0, 100), {8, 36}, cv::FONT_HERSHEY_PLAIN, 0.9,
                cv::Scalar(255, 255, 0), 1, cv::LINE_AA);
  }
  return image;
}

cv::Mat DrawInstances(const PerceptionContext& context) {
  const cv::Mat& labels = context.segmentation.labels;
  cv::Mat image = context.heightmap.rgb.clone();
  for (int r = 0; r < labels.rows; ++r) {
    for (int c = 0; c < labels.cols; ++c) {
      cv::Vec3b& px = image.at<cv::Vec3b>(r, c);
      if (std::isnan(context.heightmap.height_m.at<float>(r, c))) {
        px = {0, 0, 0};
        continue;
      }
      const int l = labels.at<std::int32_t>(r, c);
      if (l < 0) continue;
      // A per-label tint from a golden-ratio hue walk, mixed half and half with the cell colour.
      const double hue = std::fmod(0.618034 * (l + 1), 1.0) * 6.0;
      const double f = hue - std::floor(hue);
      const std::array<double, 6> ramp = {1.0, 1.0 - f, 0.0, 0.0, f, 1.0};
      const int sector = static_cast<int>(hue);
      const double tint[3] = {ramp[static_cast<std::size_t>(sector % 6)],
                              ramp[static_cast<std::size_t>((sector + 4) % 6)],
                              ramp[static_cast<std::size_t>((sector + 2) % 6)]};
      for (int ch = 0; ch < 3; ++ch) px[ch] = static_cast<std::uint8_t>(0.5 * px[ch] + 127.0 * tint[ch]);
    }
  }
  return image;
}

}  // namespace foresight::perception
