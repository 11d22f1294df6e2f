#include "latency_plot.hpp"

#include "commands.hpp"

#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <string>
#include <vector>

namespace foresight::apps {
namespace {

constexpr int kPanelHeight = 440, kLeft = 100, kRight = 40, kTop = 64, kBottom = 64, kMinWidthPx = 480;
constexpr double kMinCount = 0.5;  // the y axis starts below 1 so that a single sample shows
const cv::Scalar kBlack(0, 0, 0), kGrid(225, 225, 225), kBar(180, 119, 31), kRed(0, 0, 220), kGrey(90, 90, 90);
constexpr int kFont = cv::FONT_HERSHEY_SIMPLEX;

// Log-log axes over the plot rectangle: x in log10 ns, y in log10 count.
struct Axes {
  cv::Rect plot;
  double x0_log, x1_log, y0_log, y1_log;
  double X(double ns) const { return plot.x + (std::log10(ns) - x0_log) / (x1_log - x0_log) * plot.width; }
  double Y(double count) const {
    return plot.y + plot.height - (std::log10(count) - y0_log) / (y1_log - y0_log) * plot.height;
  }
};

std::string Duration(std::int64_t ns, bool ms) {
  char text[48];
  std::snprintf(text, sizeof(text), ms ? "%.2f ms" : "%.1f us", static_cast<double>(ns) / (ms ? 1e6 : 1e3));
  return text;
}

std::string DecadeDuration(int decade) {
  static constexpr const char* kUnits[] = {"ns", "us", "ms", "s"};
  const int unit = std::clamp(decade / 3, 0, 3);
  const double value = std::pow(10.0, decade - 3 * unit);
  char text[32];
  std::snprintf(text, sizeof(text), "%g %s", value, kUnits[unit]);
  return text;
}

std::string DecadeCount(int decade) {
  static constexpr const char* kSuffix[] = {"", "k", "M", "G", "T"};
  const int group = std::clamp(decade / 3, 0, 4);
  char text[32];
  std::snprintf(text, sizeof(text), "%g%s", std::pow(10.0, decade - 3 * group), kSuffix[group]);
  return text;
}

void Text(cv::Mat& image, const std::string& text, cv::Point at, double scale, const cv::Scalar& colour,
          int thickness = 1) {
  cv::putText(image, text, at, kFont, scale, colour, thickness, cv::LINE_AA);
}
int TextWidth(const std::string& text, double scale, int thickness = 1) {
  int baseline = 0;
  return cv::getTextSize(text, kFont, scale, thickness, &baseline).width;
}

// Decade grid lines and labels, minor ticks at 2..9 on the x axis.
void DrawGrid(cv::Mat& panel, const Axes& a) {
  const int bottom = a.plot.y + a.plot.height;
  for (int d = static_cast<int>(std::ceil(a.x0_log)); d <= static_cast<int>(std::floor(a.x1_log)); ++d) {
    const int x = static_cast<int>(std::lround(a.X(std::pow(10.0, d))));
    cv::line(panel, {x, a.plot.y}, {x, bottom}, kGrid, 1);
    const std::string label = DecadeDuration(d);
    Text(panel, label, {x - TextWidth(label, 0.55) / 2, bottom + 24}, 0.55, kBlack);
    for (int m = 2; m <= 9 && d < static_cast<int>(std::floor(a.x1_log)); ++m) {
      const int xm = static_cast<int>(std::lround(a.X(m * std::pow(10.0, d))));
      cv::line(panel, {xm, bottom}, {xm, bottom + 5}, kBlack, 1);
    }
  }
  for (int d = 0; d <= static_cast<int>(std::floor(a.y1_log)); ++d) {
    const int y = static_cast<int>(std::lround(a.Y(std::pow(10.0, d))));
    cv::line(panel, {a.plot.x, y}, {a.plot.x + a.plot.width, y}, kGrid, 1);
    const std::string label = DecadeCount(d);
    Text(panel, label, {a.plot.x - 10 - TextWidth(label, 0.55), y + 6}, 0.55, kBlack);
  }
  const std::string x_title = "duration (log scale)";
  Text(panel, x_title, {a.plot.x + a.plot.width - TextWidth(x_title, 0.6), bottom + 52}, 0.6, kBlack);
  Text(panel, "count (log scale)", {a.plot.x - 80, a.plot.y - 10}, 0.55, kBlack);
}

// A labelled vertical line, the label on the side asked for unless it would leave the plot.
void Marker(cv::Mat& panel, const Axes& a, std::int64_t ns, const std::string& label, const cv::Scalar& colour,
            int thickness, int label_y, bool label_right) {
  const int x = static_cast<int>(std::lround(a.X(static_cast<double>(ns))));
  if (x < a.plot.x || x > a.plot.x + a.plot.width) return;
  cv::line(panel, {x, a.plot.y}, {x, a.plot.y + a.plot.height}, colour, thickness, cv::LINE_AA);
  const int width = TextWidth(label, 0.55);
  if (label_right && x + 6 + width > a.plot.x + a.plot.width) label_right = false;
  if (!label_right && x - 6 - width < a.plot.x) label_right = true;
  const int text_x = label_right ? x + 6 : x - 6 - width;
  Text(panel, label, {text_x, a.plot.y + label_y}, 0.55, colour);
}

cv::Mat DrawPanel(const rt::LatencyEntry& e, int width_px) {
  const rt::LatencySummary& s = e.summary;
  if (s.count == 0 || e.buckets.empty()) {
    cv::Mat strip(56, width_px, CV_8UC3, cv::Scalar(255, 255, 255));
    Text(strip, e.name + ": no samples", {kLeft, 30}, 0.75, kBlack, 2);
    return strip;
  }
  cv::Mat panel(kPanelHeight, width_px, CV_8UC3, cv::Scalar(255, 255, 255));
  const bool ms = rt::LatencyDisplayUnit(e) == "ms";
  // Title: the name and the tail figures; the description under the plot, left.
  const cv::Rect plot(kLeft, kTop, width_px - kLeft - kRight, kPanelHeight - kTop - kBottom);
  Text(panel, e.description, {plot.x, plot.y + plot.height + 52}, 0.6, kGrey);
  std::string title = e.name + ": p99 " + Duration(s.p99_ns, ms) + ", p99.9 " + Duration(s.p999_ns, ms) + ", max " +
                      Duration(s.max_ns, ms) + ", n = " + std::to_string(s.count);
  if (s.budget_ns > 0)
    title += ", misses " + std::to_string(s.misses) + " (longest run " + std::to_string(s.longest_miss_run) + ")";
  Text(panel, title, {kLeft, 30}, 0.75, kBlack, 2);

  // The x range in whole decades: from the smallest positive edge (100 ns for the first bucket)
  // to past the maximum and the budget.
  const double lowest_ns = std::max<double>(100.0, static_cast<double>(e.buckets.front().lower_ns));
  double highest_ns = std::max<double>({static_cast<double>(e.buckets.back().upper_ns), static_cast<double>(s.max_ns),
                                        1.02 * static_cast<double>(e.buckets.back().lower_ns)});
  double low_ns = lowest_ns;
  if (s.budget_ns > 0) {
    low_ns = std::min(low_ns, static_cast<double>(s.budget_ns));
    highest_ns = std::max(highest_ns, static_cast<double>(s.budget_ns));
  }
  Axes a{plot, std::floor(std::log10(low_ns)), std::ceil(std::log10(highest_ns * 1.0001)), std::log10(kMinCount), 1.0};
  a.x1_log = std::max(a.x1_log, a.x0_log + 1.0);

  // Buckets at least a pixel wide as bars; narrower ones summed per pixel column.
  struct Bar {
    int x0, x1;
    double count;
  };
  std::vector<Bar> bars;
  std::vector<double> columns(static_cast<std::size_t>(plot.width), 0.0);
  for (const rt::LatencyBucket& b : e.buckets) {
    // An overflow bucket holding only 10 s exactly has no width: draw it 2% wide.
    const double upper_ns = std::max(static_cast<double>(b.upper_ns), 1.02 * static_cast<double>(b.lower_ns));
    const double px0 = a.X(std::max(static_cast<double>(b.lower_ns), std::pow(10.0, a.x0_log)));
    const double px1 = a.X(std::max(upper_ns, std::pow(10.0, a.x0_log)));
    if (px1 - px0 >= 1.0) {
      bars.push_back(
          {static_cast<int>(std::floor(px0)), static_cast<int>(std::ceil(px1)) - 1, static_cast<double>(b.count)});
    } else {
      const int column = std::clamp(static_cast<int>(std::floor(px0)) - plot.x, 0, plot.width - 1);
      columns[static_cast<std::size_t>(column)] += static_cast<double>(b.count);
    }
  }
  for (int c = 0; c < plot.width; ++c) {
    if (columns[static_cast<std::size_t>(c)] > 0)
      bars.push_back({plot.x + c, plot.x + c, columns[static_cast<std::size_t>(c)]});
  }
  double top_count = 1.0;
  for (const Bar& bar : bars) top_count = std::max(top_count, bar.count);
  a.y1_log = std::max(1.0, std::ceil(std::log10(top_count * 1.0001)));

  // Grid, bars, then the percentile and budget lines over them.
  DrawGrid(panel, a);
  const int bottom = plot.y + plot.height - 1;
  for (const Bar& bar : bars) {
    const int top = static_cast<int>(std::lround(a.Y(bar.count)));
    cv::rectangle(panel, cv::Point(std::max(bar.x0, plot.x + 1), top),
                  cv::Point(std::min(bar.x1, plot.x + plot.width - 1), bottom), kBar, cv::FILLED);
  }
  Marker(panel, a, s.p99_ns, "p99", kGrey, 1, 40, false);
  Marker(panel, a, s.p999_ns, "p99.9", kGrey, 1, 60, false);
  if (s.budget_ns > 0) Marker(panel, a, s.budget_ns, "budget " + Duration(s.budget_ns, ms), kRed, 2, 20, true);
  cv::rectangle(panel, plot, kBlack, 1);
  return panel;
}

}  // namespace

cv::Mat DrawLatencyPlot(const rt::LatencyReport& report, int width_px) {
  width_px = std::max(width_px, kMinWidthPx);
  std::vector<cv::Mat> panels;
  for (const rt::LatencyEntry& e : report.entries) panels.push_back(DrawPanel(e, width_px));
  if (panels.empty()) {
    cv::Mat empty(120, width_px, CV_8UC3, cv::Scalar(255, 255, 255));
    Text(empty, "no latency entries", {kLeft, 70}, 0.8, kGrey, 2);
    return empty;
  }
  cv::Mat image;
  cv::vconcat(panels, image);
  return image;
}

void WriteLatencyPlot(const rt::LatencyReport& report, const std::filesystem::path& path, int width_px) {
  const cv::Mat image = DrawLatencyPlot(report, width_px);
  bool written = false;
  try {
    written = cv::imwrite(path.string(), image);
  } catch (const cv::Exception&) {
    written = false;
  }
  if (!written) throw CommandError(path.string() + ": cannot write the latency plot");
}

}  // namespace foresight::apps
