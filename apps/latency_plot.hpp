// Pictures of latency histograms (latency.png): one panel per report entry, stacked, with the
// duration on a log x axis and the count on a log y axis, the budget as a labelled red line and
// the entry's name, p99 and p99.9 in the panel's title.
#pragma once

#include "foresight/rt/latency_report.hpp"

#include <opencv2/core.hpp>

#include <filesystem>

namespace foresight::apps {

// The panels, `width_px` wide (at least 480; readable from 1600 px). Bucket counts as bars
// between the bucket edges; buckets narrower than a pixel column are summed into it. An entry
// without samples gets a one-line strip that says so.
cv::Mat DrawLatencyPlot(const rt::LatencyReport& report, int width_px = 1600);
// Draws and writes a PNG; throws CommandError naming the file when it cannot be written.
void WriteLatencyPlot(const rt::LatencyReport& report, const std::filesystem::path& path, int width_px = 1600);

}  // namespace foresight::apps
