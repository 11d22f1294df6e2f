// Frames through POSIX shared memory: a camera bridge (any process that talks to the camera)
// writes each RGB-D frame into a named segment; the controller's camera source reads the newest.
// Two frame slots, each guarded by a sequence counter (odd while written), so the writer never
// waits for the reader and the reader detects a frame overwritten while it copied it and takes
// the newer one. The byte layout is docs/camera-bridge.md; ShmCameraWriter is the reference writer.
//
// The reader copies into the frame's own buffers: after the first frame Grab allocates nothing.
// A bridge that stops writing shows as no new frame (the controller's freshness watchdog then
// holds the arm); one that starts again under the same name is picked up.
#pragma once

#include "foresight/perception/camera_source.hpp"

#include <cstddef>
#include <cstdint>
#include <string>

namespace foresight::perception {

// One mapping of a segment (both sides); not copyable.
class ShmMapping {
 public:
  ShmMapping() = default;
  ShmMapping(void* base, std::size_t bytes, std::uint64_t inode) : base_(base), bytes_(bytes), inode_(inode) {}
  ShmMapping(ShmMapping&& other) noexcept;
  ShmMapping& operator=(ShmMapping&& other) noexcept;
  ShmMapping(const ShmMapping&) = delete;
  ShmMapping& operator=(const ShmMapping&) = delete;
  ~ShmMapping();

  std::byte* data() const { return static_cast<std::byte*>(base_); }
  std::size_t bytes() const { return bytes_; }
  std::uint64_t inode() const { return inode_; }
  explicit operator bool() const { return base_ != nullptr; }

 private:
  void* base_ = nullptr;
  std::size_t bytes_ = 0;
  std::uint64_t inode_ = 0;
};

// The writer's side: creates (or replaces) the segment `name` ("/foresight-camera") for frames
// of `camera`'s size, and removes it when destroyed.
class ShmCameraWriter {
 public:
  ShmCameraWriter(const std::string& name, const models::CameraModel& camera, bool with_rgb);
  ~ShmCameraWriter();
  ShmCameraWriter(const ShmCameraWriter&) = delete;
  ShmCameraWriter& operator=(const ShmCameraWriter&) = delete;

  // Publishes one frame: depth CV_16UC1 and (when the segment has colour) rgb CV_8UC3, both of
  // the camera's size. Throws CameraError on a wrong size or type.
  void Write(const cv::Mat& depth, const cv::Mat& rgb, std::int64_t capture_ns);
  std::uint64_t frames_written() const { return frames_; }

  // Test hook: start overwriting the newest frame's slot and stop half-way (its counter odd), as
  // a writer two frames ahead of a slow reader would be.
  void StartOverwritingNewestForTest();

 private:
  std::string name_;
  ShmMapping map_;
  std::uint64_t frames_ = 0;
};

class ShmCameraSource final : public CameraSource {
 public:
  // Opens and checks the segment; throws CameraError naming the segment and what is wrong
  // (missing, too small, not a Foresight camera segment, a bad camera model).
  explicit ShmCameraSource(const std::string& segment);

  const std::string& name() const override { return name_; }
  const models::CameraModel& camera() const override { return camera_; }
  bool Grab(CameraFrame* frame) override;
  // Frames the writer overwrote while they were copied (the newer one was taken instead), and
  // frames it published that were never grabbed.
  std::uint64_t torn_reads() const { return torn_; }
  std::uint64_t skipped_frames() const { return skipped_; }

 private:
  void Map();
  bool CopyFrame(std::uint64_t number, CameraFrame* frame);
  void ReopenIfReplaced();

  std::string segment_, name_;
  ShmMapping map_;
  models::CameraModel camera_;
  bool with_rgb_ = false;
  std::uint64_t last_ = 0, torn_ = 0, skipped_ = 0;
  std::int64_t last_reopen_check_ns_ = 0;
};

}  // namespace foresight::perception
