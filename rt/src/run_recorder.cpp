#include "foresight/rt/run_recorder.hpp"

#include "foresight/rt/record_codec.hpp"

#include <nlohmann/json.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include <cstdio>

namespace foresight::rt {
namespace {

using nlohmann::json;

// Foxglove finds its schemas by name; the JSON schemas say which fields the messages carry.
constexpr const char* kLogSchema = R"({"title":"foxglove.Log","type":"object","properties":{
"timestamp":{"type":"object","properties":{"sec":{"type":"integer"},"nsec":{"type":"integer"}}},
"level":{"type":"integer"},"message":{"type":"string"},"name":{"type":"string"},"file":{"type":"string"},
"line":{"type":"integer"}}})";
constexpr const char* kSceneSchema = R"({"title":"foxglove.SceneUpdate","type":"object","properties":{
"deletions":{"type":"array"},"entities":{"type":"array","items":{"type":"object","properties":{
"timestamp":{"type":"object"},"frame_id":{"type":"string"},"id":{"type":"string"},"lifetime":{"type":"object"},
"frame_locked":{"type":"boolean"},"metadata":{"type":"array"},"lines":{"type":"array"}}}}}})";
constexpr const char* kJsonObject = R"({"type":"object"})";
constexpr const char* kImageSchema = R"({"title":"foxglove.CompressedImage","type":"object","properties":{
"timestamp":{"type":"object","properties":{"sec":{"type":"integer"},"nsec":{"type":"integer"}}},
"frame_id":{"type":"string"},"data":{"type":"string","contentEncoding":"base64"},"format":{"type":"string"}}})";

std::string Base64(const std::vector<std::uint8_t>& bytes) {
  static constexpr char kDigits[] = "ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";
  std::string out;
  out.reserve((bytes.size() + 2) / 3 * 4);
  for (std::size_t i = 0; i < bytes.size(); i += 3) {
    const std::uint32_t b = (std::uint32_t{bytes[i]} << 16) |
                            (i + 1 < bytes.size() ? std::uint32_t{bytes[i + 1]} << 8 : 0u) |
                            (i + 2 < bytes.size() ? std::uint32_t{bytes[i + 2]} : 0u);
    out += kDigits[(b >> 18) & 63];
    out += kDigits[(b >> 12) & 63];
    out += i + 1 < bytes.size() ? kDigits[(b >> 6) & 63] : '=';
    out += i + 2 < bytes.size() ? kDigits[b & 63] : '=';
  }
  return out;
}

json FoxgloveTime(std::int64_t t_ns) { return {{"sec", t_ns / 1'000'000'000}, {"nsec", t_ns % 1'000'000'000}}; }

// Object i as the edges of its prism (every footprint part from the table to its top).
json PrismLines(const Observation& o, int i, bool target) {
  const models::ObjectModel& m = o.world.scene.objects[static_cast<std::size_t>(i)];
  const models::Footprint f = m.footprint_B.Transformed(o.world.state.pose(i));
  json points = json::array();
  auto point = [](const models::Vec2& p, double z) { return json{{"x", p.x()}, {"y", p.y()}, {"z", z}}; };
  for (const models::ConvexPolygon& part : f.parts()) {
    for (int v = 0; v < part.size(); ++v) {
      const models::Vec2& a = part[v];
      const models::Vec2& b = part[(v + 1) % part.size()];
      for (const double z : {0.0, m.height_m}) {
        points.push_back(point(a, z));
        points.push_back(point(b, z));
      }
      points.push_back(point(a, 0.0));
      points.push_back(point(a, m.height_m));
    }
  }
  const json color = target ? json{{"r", 0.9}, {"g", 0.2}, {"b", 0.1}, {"a", 1.0}}
                            : json{{"r", 0.6}, {"g", 0.6}, {"b", 0.65}, {"a", 1.0}};
  const json pose = {{"position", {{"x", 0.0}, {"y", 0.0}, {"z", 0.0}}},
                     {"orientation", {{"x", 0.0}, {"y", 0.0}, {"z", 0.0}, {"w", 1.0}}}};
  return {{"type", 2},        {"pose", pose},   {"thickness", 0.002},      {"scale_invariant", false},
          {"points", points}, {"color", color}, {"colors", json::array()}, {"indices", json::array()}};
}

json SceneUpdate(const Observation& o) {
  json entities = json::array();
  for (int i = 0; i < o.world.state.num_objects; ++i) {
    const bool target = i == o.world.scene.target && o.target_found;
    entities.push_back({{"timestamp", FoxgloveTime(o.capture_ns)},
                        {"frame_id", "world"},
                        {"id", "object-" + std::to_string(ObjectId(o, i))},
                        {"lifetime", FoxgloveTime(0)},
                        {"frame_locked", false},
                        {"metadata", json::array()},
                        {"lines", json::array({PrismLines(o, i, target)})}});
  }
  return {{"deletions", json::array({{{"timestamp", FoxgloveTime(o.capture_ns)}, {"type", 1}, {"id", ""}}})},
          {"entities", entities}};
}

const char* ReceiveKind(CanLogEntry::Kind k) {
  switch (k) {
    case CanLogEntry::Kind::kReceived:
      return "frame";
    case CanLogEntry::Kind::kNothing:
      return "nothing";
    case CanLogEntry::Kind::kReceiveError:
      return "error";
    case CanLogEntry::Kind::kSent:
      break;
  }
  return "sent";
}

}  // namespace

RunRecorder::RunRecorder(const std::filesystem::path& path, const RunRecorderOptions& options)
    : options_(options), writer_(path), can_(options.can_queue_entries) {
  const std::uint16_t raw = writer_.AddSchema("foresight.Json", "jsonschema", McapBytes(kJsonObject));
  const std::uint16_t log = writer_.AddSchema("foxglove.Log", "jsonschema", McapBytes(kLogSchema));
  const std::uint16_t scene = writer_.AddSchema("foxglove.SceneUpdate", "jsonschema", McapBytes(kSceneSchema));
  channels_.can_rx = writer_.AddChannel(kTopicCanRx, "json", raw);
  channels_.can_tx = writer_.AddChannel(kTopicCanTx, "json", raw);
  channels_.observations = writer_.AddChannel(kTopicObservations, "json", raw);
  channels_.decisions = writer_.AddChannel(kTopicDecisions, "json", raw);
  channels_.log = writer_.AddChannel(kTopicMissionLog, "json", log);
  channels_.scene = writer_.AddChannel(kTopicScene, "json", scene);
  channels_.summary = writer_.AddChannel(kTopicSummary, "json", raw);
  const std::uint16_t image = writer_.AddSchema("foxglove.CompressedImage", "jsonschema", McapBytes(kImageSchema));
  channels_.depth = writer_.AddChannel("/camera/depth", "json", image);
  channels_.color = writer_.AddChannel("/camera/color", "json", image);
  drain_ = std::thread([this] { DrainLoop(); });
}

RunRecorder::~RunRecorder() {
  if (finished_) return;
  try {
    Finish(json::object());
  } catch (const std::exception& e) {
    std::fprintf(stderr, "record: %s\n", e.what());
  }
}

void RunRecorder::WriteMetadata(const std::string& name, const McapMap& entries) {
  const std::lock_guard<std::mutex> lock(mutex_);
  writer_.WriteMetadata(name, entries);
}

void RunRecorder::OnCan(const CanLogEntry& entry) { can_.TryPush(entry); }

void RunRecorder::OnObservation(std::int64_t asked_ns, std::int64_t returned_ns, const Observation& seen) {
  // The CAN traffic up to this moment goes first, so the log stays in the order things happened.
  Drain();
  const std::lock_guard<std::mutex> lock(mutex_);
  WriteJson(channels_.observations, seen.capture_ns,
            {{"asked_ns", asked_ns}, {"returned_ns", returned_ns}, {"observation", ObservationJson(seen)}});
  WriteJson(channels_.scene, seen.capture_ns, SceneUpdate(seen));
  WriteFrame(seen);
}

void RunRecorder::OnFrame(const perception::CameraFrame& frame) {
  std::unique_lock<std::mutex> lock(frame_mutex_, std::try_to_lock);
  // The writer has the kept frame, or (every frame) has not written it yet: this one is not kept.
  if (!lock.owns_lock() || (options_.every_frame && kept_capture_ns_ >= 0)) {
    if (options_.every_frame) frames_dropped_.fetch_add(1, std::memory_order_relaxed);
    return;
  }
  frame.input.depth.copyTo(kept_.input.depth);
  frame.input.rgb.copyTo(kept_.input.rgb);
  kept_.capture_ns = frame.capture_ns;
  kept_capture_ns_ = frame.capture_ns;
}

void RunRecorder::WriteFrame(const Observation& seen) {
  const std::lock_guard<std::mutex> lock(frame_mutex_);
  if (kept_capture_ns_ >= 0 && kept_capture_ns_ == seen.capture_ns) WriteKeptFrame();
}

void RunRecorder::WriteKeptFrame() {
  const std::int64_t t_ns = kept_capture_ns_;
  auto image = [&](std::uint16_t channel, const cv::Mat& m, bool rgb) {
    if (m.empty()) return;
    std::vector<std::uint8_t> png;
    cv::Mat bgr;
    if (rgb) cv::cvtColor(m, bgr, cv::COLOR_RGB2BGR);
    if (!cv::imencode(".png", rgb ? bgr : m, png)) return;
    WriteJson(channel, t_ns,
              {{"timestamp", FoxgloveTime(t_ns)}, {"frame_id", "camera"}, {"data", Base64(png)}, {"format", "png"}});
  };
  image(channels_.depth, kept_.input.depth, false);
  image(channels_.color, kept_.input.rgb, true);
  kept_capture_ns_ = -1;
  frames_written_.fetch_add(1, std::memory_order_relaxed);
}

void RunRecorder::OnDecision(const DecisionRecord& d) {
  Drain();
  const std::lock_guard<std::mutex> lock(mutex_);
  WriteJson(channels_.decisions, d.t_ns,
            {{"t_ns", d.t_ns}, {"decision_ms", d.decision_ms}, {"plan", PlanJson(d.plan)}});
}

void RunRecorder::OnLog(std::int64_t t_ns, const std::string& line) {
  const std::lock_guard<std::mutex> lock(mutex_);
  WriteJson(channels_.log, t_ns,
            {{"timestamp", FoxgloveTime(t_ns)},
             {"level", 2},
             {"message", line},
             {"name", "mission"},
             {"file", ""},
             {"line", 0}});
}

void RunRecorder::WriteJson(std::uint16_t channel, std::int64_t t_ns, const json& message) {
  const std::string text = message.dump();
  const auto t = static_cast<std::uint64_t>(std::max<std::int64_t>(0, t_ns));
  writer_.Write(channel, sequence_[channel]++, t, t, McapBytes(text));
}

void RunRecorder::Drain() {
  const std::lock_guard<std::mutex> lock(mutex_);
  if (options_.every_frame) {
    const std::lock_guard<std::mutex> frame_lock(frame_mutex_);
    if (kept_capture_ns_ >= 0) WriteKeptFrame();
  }
  CanLogEntry e;
  while (can_.TryPop(&e)) {
    if (e.kind == CanLogEntry::Kind::kSent) {
      WriteJson(channels_.can_tx, e.t_ns, {{"status", e.send_status}, {"frame", CanFrameJson(e.frame)}});
    } else {
      json m = {{"kind", ReceiveKind(e.kind)}};
      if (e.kind == CanLogEntry::Kind::kReceived) m["frame"] = CanFrameJson(e.frame);
      WriteJson(channels_.can_rx, e.t_ns, m);
    }
  }
}

void RunRecorder::DrainLoop() {
  auto last_flush = std::chrono::steady_clock::now();
  while (!stop_.load(std::memory_order_acquire)) {
    std::this_thread::sleep_for(options_.drain_period);
    try {
      Drain();
      if (std::chrono::steady_clock::now() - last_flush >= options_.flush_period) {
        const std::lock_guard<std::mutex> lock(mutex_);
        writer_.Flush();
        last_flush = std::chrono::steady_clock::now();
      }
    } catch (const std::exception& e) {
      // A disk that fills up: say so once and stop recording; the controller runs on.
      std::fprintf(stderr, "record: %s; recording stopped\n", e.what());
      return;
    }
  }
}

void RunRecorder::Finish(json summary) {
  if (finished_) return;
  finished_ = true;
  stop_.store(true, std::memory_order_release);
  if (drain_.joinable()) drain_.join();
  Drain();
  summary["can_entries_dropped"] = can_.dropped();
  summary["camera_frames_written"] = frames_written_.load();
  summary["camera_frames_dropped"] = frames_dropped_.load();
  const std::lock_guard<std::mutex> lock(mutex_);
  WriteJson(channels_.summary, summary.value("end_ns", std::int64_t{0}), summary);
  writer_.Close();
}

}  // namespace foresight::rt
