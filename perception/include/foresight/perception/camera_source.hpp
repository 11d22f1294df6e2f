// Where the controller's RGB-D frames come from on the robot: a camera source hands over the
// newest frame it has. Two sources ship: one that reads frames a camera bridge writes into POSIX
// shared memory (shm_camera.hpp, the layout in docs/camera-bridge.md), and one that replays a
// directory of PNG depth/colour pairs with their camera.json (development, tests, recorded runs).
// A simulator may implement the interface too and render frames on demand.
//
// camera.json (as `foresight sim` writes it): width_px, height_px, fx_px, fy_px, cx_px, cy_px,
// depth_unit_m, and X_WC as a 4x4 row-major array (the camera's pose in the world frame W).
#pragma once

#include "foresight/perception/rgbd_input.hpp"

#include <cstdint>
#include <filesystem>
#include <stdexcept>
#include <string>
#include <vector>

namespace foresight::perception {

// A source that cannot give frames (a missing file, a broken segment); the text names the
// source, the item and the problem.
class CameraError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

struct CameraFrame {
  RgbdInput input;              // depth CV_16UC1 in camera.depth_unit_m counts; rgb may be empty
  std::int64_t capture_ns = 0;  // when it was taken, CLOCK_MONOTONIC (the controller's wall clock)
  std::uint64_t sequence = 0;   // the source's frame number, from 1; a gap means frames were skipped
};

class CameraSource {
 public:
  virtual ~CameraSource() = default;
  // "shm:/foresight-camera", "replay:frames/", for messages.
  virtual const std::string& name() const = 0;
  // Image size, intrinsics and pose of every frame the source gives.
  virtual const models::CameraModel& camera() const = 0;
  // The newest frame not handed over yet, into *frame (its buffers are reused when the size
  // fits); false when there is none. Does not block. Throws CameraError when the source breaks.
  virtual bool Grab(CameraFrame* frame) = 0;
  // A frame taken at or after `not_before_ns` is wanted (a simulator renders one then); sources
  // that stream on their own ignore it.
  virtual void Want(std::int64_t not_before_ns) { (void)not_before_ns; }
};

// Reads camera.json; errors name the file and the field.
models::CameraModel LoadCameraJson(const std::filesystem::path& path);
// camera.json's text for a camera model (what LoadCameraJson reads back).
std::string CameraJson(const models::CameraModel& camera);

struct ReplayOptions {
  std::int64_t period_ns = 33'333'333;  // one frame per period of the clock below (30 Hz); 0: every Grab
  bool loop = false;                    // start again after the last frame (else: no more frames)
};

// Replays <dir>/camera.json and the frames <stem>_depth.png (16-bit, depth_unit_m counts) with
// an optional <stem>_rgb.png, in the stems' lexicographic order. Each frame is stamped with the
// time it is handed over (CLOCK_MONOTONIC). Reads PNG files, so Grab allocates: a development
// source, not the robot's.
class ReplayCameraSource final : public CameraSource {
 public:
  // Throws CameraError when the directory has no camera.json or no depth frame.
  explicit ReplayCameraSource(const std::filesystem::path& dir, const ReplayOptions& options = {});

  const std::string& name() const override { return name_; }
  const models::CameraModel& camera() const override { return camera_; }
  bool Grab(CameraFrame* frame) override;
  int frame_count() const { return static_cast<int>(stems_.size()); }

 private:
  std::filesystem::path dir_;
  ReplayOptions options_;
  std::string name_;
  models::CameraModel camera_;
  std::vector<std::string> stems_;
  std::size_t next_ = 0;
  std::uint64_t sequence_ = 0;
  std::int64_t last_ns_ = 0;
};

}  // namespace foresight::perception
