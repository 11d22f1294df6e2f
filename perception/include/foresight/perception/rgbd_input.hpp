// Input of the perception pipeline: one RGB-D frame and the camera that took it. Plain data: the
// images are cv::Mat headers (shallow, reference-counted), so building an input copies no pixels.
// Camera frame C: x right, y down, z forward (optical axis); world frame W: robot base, z up, m.
#pragma once

#include "foresight/models/camera_model.hpp"

#include <array>
#include <opencv2/core.hpp>
#include <string_view>

namespace foresight::perception {

struct RgbdInput {
  // CV_16UC1 in depth_unit_m counts along the optical axis (0 = no measurement), or CV_32FC1 in
  // metres (0, NaN and inf = no measurement). Size camera.width_px x camera.height_px.
  cv::Mat depth;
  // CV_8UC3 in R, G, B order, the same size as depth and registered to it. May be empty: the
  // pipeline then segments by depth alone and cannot find the target by colour.
  cv::Mat rgb;
  models::CameraModel camera{};
};

// A fixed-capacity message for run-time errors (formatting never allocates; long text is cut).
class Message {
 public:
  void Clear() {
    length_ = 0;
    text_[0] = '\0';
  }
  void Set(const char* format, ...) __attribute__((format(printf, 2, 3)));
  std::string_view view() const { return {text_.data(), length_}; }
  bool empty() const { return length_ == 0; }

 private:
  std::array<char, 240> text_{};
  std::size_t length_ = 0;
};

// Checks that a camera model is usable: positive finite focal lengths, a finite principal point,
// a positive finite depth unit, a positive image size and a finite rigid X_WC. On failure writes
// "camera: <field> is <value>, expected <what>" to *error and returns false. No allocation.
bool CheckCamera(const models::CameraModel& camera, Message* error);

// Checks a frame against the image size the pipeline was configured for: depth present, of a
// supported type and the expected size; rgb, when present, CV_8UC3 of the depth's size; the
// camera as CheckCamera. Returns false with the first problem in *error, e.g.
// "depth: size is 320x240, expected 640x480 (configured camera)". No allocation.
bool CheckFrame(const RgbdInput& input, int width_px, int height_px, Message* error);

}  // namespace foresight::perception
