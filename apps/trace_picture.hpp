// A picture of a trace (DIR/trace.json, Chrome trace-event JSON): one track per thread, each
// span ("X", or a "B"/"E" pair) a bar over the time axis, for reports where Perfetto cannot be
// opened. Perfetto (ui.perfetto.dev) remains the tool to explore a trace.
#pragma once

#include <opencv2/core.hpp>

#include <filesystem>
#include <optional>

namespace foresight::apps {

// `from_ms`/`to_ms`: the window on the trace's own time (ms from its first event); default all.
// Throws CommandError naming the file when it is not a trace.
cv::Mat DrawTrace(const std::filesystem::path& trace_json, std::optional<double> from_ms, std::optional<double> to_ms,
                  int width_px = 1600);

}  // namespace foresight::apps
