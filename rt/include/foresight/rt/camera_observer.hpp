// The mission's observer on camera frames: a perception thread takes the newest frame from a
// camera source, runs the perception pipeline on it and publishes the estimate through a
// latest-value buffer; the mission asks for the first estimate of a frame taken after a moment.
//
// Freshness watchdog: when no frame taken at or after the asked moment has been perceived within
// max_wait_ns (wall time, whatever the controller's clock), Observe returns the newest estimate
// it has, marked stale, with the problem ("no frame from shm:/foresight-camera for 2000 ms"):
// the mission then holds the arm and looks again, and ends the task after a few such tries. A
// source that throws (a camera gone) is answered at once, with its error as the problem.
//
// Held: after a lift the target counts as held when its colour is seen at least held_min_top_m
// above the table (lifted between the fingers), whole or cut into pieces by the fingers.
//
// Threads: the perception thread (normal priority) is the source's only user; Observe is for
// one other thread (the mission). The perception thread's loop allocates nothing after its first
// frame when the source does not (ShmCameraSource).
#pragma once

#include "foresight/perception/camera_source.hpp"
#include "foresight/perception/pipeline.hpp"
#include "foresight/rt/clock.hpp"
#include "foresight/rt/controller_profile.hpp"
#include "foresight/rt/observer.hpp"
#include "foresight/rt/triple_buffer.hpp"

#include <atomic>
#include <cstdint>
#include <thread>

namespace foresight::rt {

struct CameraObserverConfig {
  perception::PerceptionConfig perception{};  // its camera's image size is replaced by the source's
  std::int64_t max_wait_ns = 2'000'000'000;   // the freshness watchdog (wall time)
  std::int64_t poll_period_ns = 2'000'000;    // the perception thread's pause when no frame came
  double held_min_top_m = 0.12;               // robot.yaml camera.held_min_top_m (rt::CameraObserverSettings)
  // Each perceived object is planned as this much larger on every side (models::WithCollisionMargin):
  // a clearance for the planner, e.g. the reference world's collision margin in simulation.
  double object_margin_m = 0.0;
  // The clock frames are stamped on and the watchdog counts on: null for this machine's
  // CLOCK_MONOTONIC (a camera bridge); in lockstep the controller's virtual clock, so that a
  // simulated camera's silence is judged in simulated time. Must outlive the observer.
  const Clock* clock = nullptr;
  std::int64_t max_age_ns = 150'000'000;  // a frame older than this when taken is counted (old_frames)
};

struct CameraObserverStats {
  std::uint64_t frames = 0;          // grabbed and perceived
  std::uint64_t invalid_frames = 0;  // perceived as invalid input (the message says why)
  std::uint64_t source_errors = 0;   // Grab threw (the message is the next observation's problem)
  std::uint64_t stale_answers = 0;   // Observe calls answered without a fresh frame (silence or a broken source)
  std::uint64_t old_frames = 0;      // taken more than max_age_ns after their capture (a late camera)
  std::int64_t oldest_frame_ns = 0;  // the largest such age seen, any frame
};

// Sees each perceived frame on the perception thread (a run recorder keeps the newest one for
// the log). Must not block or allocate after its first frame: the perception thread waits for it.
class FrameTap {
 public:
  virtual ~FrameTap() = default;
  virtual void OnFrame(const perception::CameraFrame& frame) = 0;
};

class CameraObserver final : public Observer {
 public:
  // The source must outlive the observer. Starts the perception thread.
  explicit CameraObserver(perception::CameraSource& source, const CameraObserverConfig& config = {});
  ~CameraObserver() override;  // stops and joins the perception thread
  CameraObserver(const CameraObserver&) = delete;
  CameraObserver& operator=(const CameraObserver&) = delete;

  Observation Observe(std::int64_t not_before_ns) override;
  CameraObserverStats stats() const;
  // Perception latency per frame and, with a trace, each frame's span (rt/controller_profile.hpp).
  // `capture_on_monotonic_clock`: frames are stamped on this machine's CLOCK_MONOTONIC (a camera
  // bridge), so the latency counts from the capture; otherwise (a simulated camera on a virtual
  // clock) from the grab. Any thread, any time; the profile must outlive the observer.
  // Each perceived frame to `tap` (null: none). Any thread, any time; the tap must outlive the
  // observer or be unset first.
  void SetFrameTap(FrameTap* tap) { tap_.store(tap, std::memory_order_release); }
  void SetProfile(ControllerProfile* profile, bool capture_on_monotonic_clock) {
    capture_on_monotonic_clock_.store(capture_on_monotonic_clock, std::memory_order_relaxed);
    profile_.store(profile, std::memory_order_release);
  }

 private:
  // One perceived frame, as the perception thread publishes it.
  struct Estimate {
    perception::Observation observation;
    std::int64_t capture_ns = -1;  // -1: nothing perceived yet
    std::uint64_t sequence = 0;
    perception::Message source_error;  // the source broke (then observation is not updated)
  };

  void Loop();
  bool PerceiveOne(perception::CameraFrame* frame, perception::PerceptionContext* context);
  Observation ToObservation(const Estimate& e, bool stale, std::int64_t waited_ns) const;

  perception::CameraSource& source_;
  CameraObserverConfig config_;
  perception::PerceptionPipeline pipeline_;
  TripleBuffer<Estimate> latest_;
  std::atomic<std::uint64_t> frames_{0}, invalid_{0}, errors_{0}, old_{0};
  std::atomic<std::int64_t> oldest_ns_{0};
  std::int64_t NowNs() const;
  std::uint64_t stale_ = 0;                  // mission thread
  std::atomic<std::int64_t> wanted_ns_{-1};  // the mission's moment, passed on to the source
  std::atomic<bool> stop_{false};
  std::atomic<ControllerProfile*> profile_{nullptr};
  std::atomic<FrameTap*> tap_{nullptr};
  std::atomic<bool> capture_on_monotonic_clock_{false};
  std::thread thread_;
};

}  // namespace foresight::rt
