// Frames through POSIX shared memory: a camera bridge (any process that talks to the camera)
// writes each RGB-D frame into a named segment; the controller's camera source reads the newest.
// A ring of N frame slots (2..64, 4 by default), each guarded by a sequence counter (odd while
// written), so the writer never waits for the reader and the reader detects a frame overwritten
// while it copied it and takes a newer one. The byte layout is docs/camera-bridge.md;
// ShmCameraWriter is the reference writer.
//
// The reader copies into the frame's own buffers: after the first frame Grab allocates nothing.
// A bridge that stops writing shows as no new frame (the controller's freshness watchdog then
// holds the arm); one that starts again under the same name is picked up.
#pragma once

#include "foresight/perception/camera_source.hpp"

#include <atomic>
#include <cstddef>
#include <cstdint>
#include <memory>
#include <string>
#include <vector>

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

// The ring's size range (slots per segment).
inline constexpr int kShmMinSlots = 2, kShmMaxSlots = 64, kShmDefaultSlots = 4;

// The writer's side: creates (or replaces) the segment `name` ("/foresight-camera") for frames
// of `camera`'s size in a ring of `slots` (2..64), and removes it when destroyed. Throws
// CameraError naming the segment for a bad camera, a slot count out of range or a failed shm call.
// One thread writes; Write never blocks and, once the images are checked, never allocates.
class ShmCameraWriter {
 public:
  ShmCameraWriter(const std::string& name, const models::CameraModel& camera, bool with_rgb,
                  int slots = kShmDefaultSlots);
  ~ShmCameraWriter();
  ShmCameraWriter(const ShmCameraWriter&) = delete;
  ShmCameraWriter& operator=(const ShmCameraWriter&) = delete;

  // Publishes one frame: depth CV_16UC1 and (when the segment has colour) rgb CV_8UC3, both of
  // the camera's size; its frame number is the last one plus 1. Throws CameraError on a wrong
  // size or type.
  void Write(const cv::Mat& depth, const cv::Mat& rgb, std::int64_t capture_ns);
  // The same with an explicit frame number `sequence` (from 1, never below the last one). The
  // last number again models a frozen camera re-sending its frame: it is published, but readers
  // see no new frame. A jump forward shows as skipped frames. Throws CameraError otherwise.
  void Write(const cv::Mat& depth, const cv::Mat& rgb, std::int64_t capture_ns, std::uint64_t sequence);
  // Frames published (re-sent ones included).
  std::uint64_t frames_written() const { return writes_; }
  int slots() const { return slots_; }

  // Test hook: start overwriting the newest frame's slot and stop half-way (its counter odd), as
  // a writer a whole ring ahead of a slow reader would be.
  void StartOverwritingNewestForTest();

 private:
  std::string name_;
  ShmMapping map_;
  int slots_ = 0;
  std::size_t slot_bytes_ = 0;
  std::uint64_t writes_ = 0, last_frame_ = 0;
};

class ShmCameraSource final : public CameraSource {
 public:
  // Opens and checks the segment; throws CameraError naming the segment and what is wrong
  // (missing, too small, not a Foresight camera segment, another layout version, a slot count
  // out of 2..64, a bad camera model).
  explicit ShmCameraSource(const std::string& segment);

  const std::string& name() const override { return name_; }
  const models::CameraModel& camera() const override { return camera_; }
  // The newest whole frame, when its number is above the last one handed out (so frames come in
  // order, and a re-sent number is no new frame). A bridge's new segment starts the count again.
  bool Grab(CameraFrame* frame) override;
  // The newest whole frame's capture time and number, without copying it or handing it out
  // (either pointer may be null); false when none is published yet or the writer kept lapping
  // the read (ask again). A re-sent frame reports the time it was re-sent with. Safe from one
  // other thread while Grab runs (a replaced segment stays mapped until the source is destroyed);
  // does not block, allocate or throw.
  bool Peek(std::int64_t* capture_ns, std::uint64_t* sequence) const;
  // Frames the writer overwrote while they were copied (a newer one was taken instead), and
  // frame numbers never handed out (published before the first Grab or between two Grabs).
  std::uint64_t torn_reads() const { return torn_; }
  std::uint64_t skipped_frames() const { return skipped_; }

 private:
  struct Mapped {
    ShmMapping map;
    std::uint32_t slots = 0;
    std::size_t slot_bytes = 0;
  };
  enum class Copy { kTaken, kNotNew, kTorn };

  void Map();
  Copy CopyFrame(const Mapped& m, std::uint64_t write, CameraFrame* frame);
  void ReopenIfReplaced();

  std::string segment_, name_;
  std::vector<std::unique_ptr<Mapped>> mapped_;  // every segment mapped so far, the current one last
  std::atomic<const Mapped*> current_{nullptr};
  models::CameraModel camera_;
  bool with_rgb_ = false;
  std::uint64_t last_write_ = 0, last_frame_ = 0, torn_ = 0, skipped_ = 0;
  std::int64_t last_reopen_check_ns_ = 0;
};

}  // namespace foresight::perception
