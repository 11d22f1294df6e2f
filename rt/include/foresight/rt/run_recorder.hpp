// `foresight run --record FILE.mcap`: every input of the controller and what it made of them, as
// channels of an MCAP file (rt/mcap.hpp) that Foxglove opens and `foresight replay` re-runs.
// Channels (JSON messages; log time = the controller's clock):
//   /can/rx          each Receive: {"kind": "frame"|"nothing"|"error", "frame"}   (replay input)
//   /can/tx          each Send: {"status", "frame"}                              (replay checks)
//   /observations    each Observe: {"asked_ns", "returned_ns", "observation"}    (replay input)
//   /decisions       each planner call: {"t_ns", "decision_ms", "plan"}          (replay input or check)
//   /mission/log     the mission's lines, schema foxglove.Log
//   /scene           the objects of each observation as prisms, schema foxglove.SceneUpdate
//   /camera/depth, /camera/color   the frame of each observation that had one (a camera
//                    observer's frame tap), PNG, schema foxglove.CompressedImage
//   /summary         the run's JSON summary and latency figures, once at the end
// Metadata records: "foresight" (version, command line, options) and "config" (each
// configuration file's text, by its name). The CAN entries come from the cycle thread through a
// wait-free queue that a drain thread empties; a full queue drops entries, counts them, and the
// summary says so (a replay then refuses the log). Chunks close every second of log time and
// the file is flushed every wall-clock second, so a run cut short replays to its last chunk.
#pragma once

#include "foresight/rt/camera_observer.hpp"
#include "foresight/rt/mcap.hpp"
#include "foresight/rt/run_tap.hpp"
#include "foresight/rt/spsc_queue.hpp"

#include <nlohmann/json_fwd.hpp>

#include <atomic>
#include <chrono>
#include <filesystem>
#include <mutex>
#include <string>
#include <thread>

namespace foresight::rt {

// Topic names, shared with the replay.
inline constexpr const char* kTopicCanRx = "/can/rx";
inline constexpr const char* kTopicCanTx = "/can/tx";
inline constexpr const char* kTopicObservations = "/observations";
inline constexpr const char* kTopicDecisions = "/decisions";
inline constexpr const char* kTopicMissionLog = "/mission/log";
inline constexpr const char* kTopicScene = "/scene";
inline constexpr const char* kTopicSummary = "/summary";

struct RunRecorderOptions {
  std::size_t can_queue_entries = std::size_t{1} << 17;  // many drain periods of a busy bus
  std::chrono::milliseconds drain_period{20};
  std::chrono::milliseconds flush_period{1000};
  // Every perceived frame, not only those of observations (the drain thread encodes them; a
  // frame that comes while the previous one is still waiting is dropped and counted).
  bool every_frame = false;
};

class RunRecorder final : public RunSink, public FrameTap {
 public:
  // Opens the file and starts the drain thread. Throws McapError naming the file.
  explicit RunRecorder(const std::filesystem::path& path, const RunRecorderOptions& options = {});
  ~RunRecorder() override;  // Finish() if not called; never throws
  RunRecorder(const RunRecorder&) = delete;
  RunRecorder& operator=(const RunRecorder&) = delete;

  // Before the run: a metadata record (e.g. "config": file name -> text).
  void WriteMetadata(const std::string& name, const McapMap& entries);

  void OnCan(const CanLogEntry& entry) override;
  void OnObservation(std::int64_t asked_ns, std::int64_t returned_ns, const Observation& seen) override;
  void OnDecision(const DecisionRecord& decision) override;
  // The perception thread's newest frame, kept (copied into reused buffers) when the writer is
  // not holding it; written as PNG when an observation of that frame is recorded.
  void OnFrame(const perception::CameraFrame& frame) override;
  // A mission log line at `t_ns` on the controller's clock.
  void OnLog(std::int64_t t_ns, const std::string& line);

  // Drains what is left, writes the summary (with "can_entries_dropped" added), closes the file.
  // Throws McapError when the file cannot be finished.
  void Finish(nlohmann::json summary);
  std::uint64_t can_entries_dropped() const { return can_.dropped(); }
  const std::filesystem::path& path() const { return writer_.path(); }

 private:
  struct Channels {
    std::uint16_t can_rx = 0, can_tx = 0, observations = 0, decisions = 0, log = 0, scene = 0, summary = 0, depth = 0,
                  color = 0;
  };
  void Drain();  // CAN entries to the file; takes mutex_
  void DrainLoop();
  void WriteJson(std::uint16_t channel, std::int64_t t_ns, const nlohmann::json& message);  // mutex_ held

  RunRecorderOptions options_;
  McapWriter writer_;
  Channels channels_;
  std::array<std::uint32_t, 16> sequence_{};
  SpscQueue<CanLogEntry> can_;
  std::mutex mutex_;        // the writer, between the drain thread and the mission thread
  std::mutex frame_mutex_;  // kept_: try-locked by the perception thread
  perception::CameraFrame kept_;
  std::int64_t kept_capture_ns_ = -1;  // the kept frame's, until written; -1: none waiting
  std::atomic<std::uint64_t> frames_written_{0}, frames_dropped_{0};
  void WriteFrame(const Observation& seen);  // mutex_ held
  void WriteKeptFrame();                     // mutex_ and frame_mutex_ held
  std::atomic<bool> stop_{false};
  bool finished_ = false;
  std::thread drain_;
};

}  // namespace foresight::rt
