#include "trace_picture.hpp"

#include "commands.hpp"

#include <nlohmann/json.hpp>
#include <opencv2/imgproc.hpp>

#include <algorithm>
#include <fstream>
#include <map>
#include <string>
#include <vector>

namespace foresight::apps {
namespace {

struct Span {
  double start_us, end_us;
  std::string name;
};

struct Track {
  std::string name;
  std::vector<Span> spans;
  std::vector<std::pair<double, std::string>> open;  // "B" not yet ended
};

// Every thread's spans from the trace's events.
std::map<std::int64_t, Track> ReadTracks(const std::filesystem::path& path, double* t0_us, double* t1_us) {
  std::ifstream in(path);
  if (!in) throw CommandError("profile: cannot open " + path.string());
  nlohmann::json j;
  try {
    j = nlohmann::json::parse(in);
  } catch (const nlohmann::json::exception& e) {
    throw CommandError("profile: " + path.string() + " is not JSON: " + e.what());
  }
  const nlohmann::json& events = j.is_object() ? j.value("traceEvents", nlohmann::json::array()) : j;
  if (!events.is_array()) throw CommandError("profile: " + path.string() + " has no traceEvents list");
  std::map<std::int64_t, Track> tracks;
  *t0_us = 1e300, *t1_us = -1e300;
  for (const nlohmann::json& e : events) {
    const std::string ph = e.value("ph", "");
    const std::int64_t tid = e.value("tid", std::int64_t{0});
    Track& t = tracks[tid];
    if (ph == "M") {
      if (e.contains("args")) t.name = e["args"].value("name", t.name);
      continue;
    }
    const double ts = e.value("ts", 0.0);
    if (ph == "X") t.spans.push_back({ts, ts + e.value("dur", 0.0), e.value("name", "")});
    if (ph == "B") t.open.emplace_back(ts, e.value("name", ""));
    if (ph == "E" && !t.open.empty()) {
      t.spans.push_back({t.open.back().first, ts, t.open.back().second});
      t.open.pop_back();
    }
    if (ph == "X" || ph == "B" || ph == "E" || ph == "i") {
      *t0_us = std::min(*t0_us, ts);
      *t1_us = std::max(*t1_us, ph == "X" ? ts + e.value("dur", 0.0) : ts);
    }
  }
  std::erase_if(tracks, [](const auto& kv) { return kv.second.spans.empty(); });
  if (tracks.empty()) throw CommandError("profile: " + path.string() + " has no spans");
  return tracks;
}

}  // namespace

cv::Mat DrawTrace(const std::filesystem::path& trace_json, std::optional<double> from_ms, std::optional<double> to_ms,
                  int width_px) {
  double t0 = 0, t1 = 0;
  const std::map<std::int64_t, Track> tracks = ReadTracks(trace_json, &t0, &t1);
  const double a = t0 + 1000.0 * from_ms.value_or(0.0), b = to_ms ? t0 + 1000.0 * *to_ms : t1;
  const int label_w = 220, row_h = 40, top = 40, bottom = 40;
  const int plot_w = width_px - label_w - 20;
  cv::Mat img(top + bottom + row_h * static_cast<int>(tracks.size()), width_px, CV_8UC3, cv::Scalar(255, 255, 255));
  const auto x_of = [&](double us) { return label_w + static_cast<int>((us - a) / std::max(b - a, 1e-9) * plot_w); };
  // Time axis: ten ticks in ms from the trace's first event.
  for (int k = 0; k <= 10; ++k) {
    const double us = a + (b - a) * k / 10.0;
    const int x = x_of(us);
    cv::line(img, {x, top - 5}, {x, img.rows - bottom}, cv::Scalar(225, 225, 225), 1);
    char text[32];
    std::snprintf(text, sizeof text, "%.1f ms", (us - t0) / 1000.0);
    cv::putText(img, text, {x - 25, img.rows - bottom + 25}, cv::FONT_HERSHEY_SIMPLEX, 0.45, cv::Scalar(60, 60, 60), 1,
                cv::LINE_AA);
  }
  // One track per thread; each span at least a pixel wide.
  int row = 0;
  const cv::Scalar colours[] = {{180, 119, 31}, {14, 127, 255}, {44, 160, 44}, {40, 39, 214}, {189, 103, 148}};
  for (const auto& [tid, track] : tracks) {
    const int y = top + row * row_h;
    cv::putText(img, track.name.empty() ? "thread " + std::to_string(tid) : track.name, {10, y + 25},
                cv::FONT_HERSHEY_SIMPLEX, 0.55, cv::Scalar(0, 0, 0), 1, cv::LINE_AA);
    for (const Span& s : track.spans) {
      if (s.end_us < a || s.start_us > b) continue;
      const int x0 = std::max(label_w, x_of(s.start_us)),
                x1 = std::min(label_w + plot_w, std::max(x_of(s.end_us), x0 + 1));
      cv::rectangle(img, {x0, y + 8}, {x1, y + row_h - 8}, colours[row % 5], cv::FILLED);
      cv::rectangle(img, {x0, y + 8}, {x1, y + row_h - 8}, cv::Scalar(255, 255, 255), 1);
      if (x1 - x0 > 8 * static_cast<int>(s.name.size()) + 8) {
        cv::putText(img, s.name, {x0 + 4, y + 26}, cv::FONT_HERSHEY_SIMPLEX, 0.45, cv::Scalar(255, 255, 255), 1,
                    cv::LINE_AA);
      }
    }
    ++row;
  }
  return img;
}

}  // namespace foresight::apps
