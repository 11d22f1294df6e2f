// Latency reports: named histogram summaries written as latency.json (read back by
// `foresight profile`) and as a Markdown table. Not real-time: everything here allocates and
// throws; take the entries from histograms outside the cycle.
#pragma once

#include "foresight/rt/latency_histogram.hpp"

#include <filesystem>
#include <string>
#include <string_view>
#include <vector>

namespace foresight::rt {

struct LatencyEntry {
  std::string name;         // e.g. "cycle_wakeup"
  std::string description;  // one line for a reader
  std::string unit;         // display unit, "us" or "ms"; empty: chosen from p99 (ms from 1 ms up)
  LatencySummary summary;
  std::vector<LatencyBucket> buckets;  // the non-empty ones, increasing
  bool operator==(const LatencyEntry&) const = default;
};

struct LatencyReport {
  std::vector<LatencyEntry> entries;
  bool operator==(const LatencyReport&) const = default;
};

// An entry from a histogram's snapshot and buckets (any thread; the histogram may be recording).
LatencyEntry MakeLatencyEntry(std::string name, std::string description, const LatencyHistogram& histogram,
                              std::string unit = "");
// The entry's display unit: its unit, or "ms" when its p99 is 1 ms or more, else "us".
std::string_view LatencyDisplayUnit(const LatencyEntry& entry);

// latency.json: {"version": 1, "entries": [{"name", "description", "unit", "count", "min_us",
// "mean_us", "p50_us", "p90_us", "p99_us", "p999_us", "p9999_us", "max_us", "budget_us" (0: none),
// "misses", "longest_miss_run", "buckets": [[lower_us, upper_us, count], ...]}]}. Times are
// microseconds with the nanoseconds kept (a write and a read give the same report back). Throws
// std::runtime_error naming the file when it cannot be written.
void WriteLatencyJson(const LatencyReport& report, const std::filesystem::path& path);
// Reads latency.json strictly (every key above, no others). Throws std::runtime_error
// "FILE: KEY: what is wrong" (e.g. "run/latency.json: entries[1].p99_us: expected a
// non-negative number"), or "FILE: cannot open" / "FILE: not valid JSON (at byte N)".
LatencyReport ReadLatencyJson(const std::filesystem::path& path);

// A Markdown table, one row per entry: name | count | p50 | p90 | p99 | p99.9 | p99.99 | max |
// budget | misses | longest miss run, with the times of each row in its display unit ("-" for an
// entry without samples).
std::string LatencyMarkdown(const LatencyReport& report);

}  // namespace foresight::rt
