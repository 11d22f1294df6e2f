#include "foresight/rt/latency_report.hpp"

#include "test_files.hpp"

#include <gtest/gtest.h>
#include <unistd.h>

#include <algorithm>
#include <filesystem>
#include <fstream>
#include <random>
#include <sstream>
#include <stdexcept>
#include <string>

namespace foresight::rt {
namespace {

using foresight::testing::ErrorOf;
using foresight::testing::TempDir;

namespace fs = std::filesystem;
constexpr std::int64_t kUs = 1000, kMs = 1'000'000;

void WriteText(const fs::path& file, const std::string& text) { std::ofstream(file) << text; }
std::string ReadText(const fs::path& file) {
  std::stringstream text;
  text << std::ifstream(file).rdbuf();
  return text.str();
}

// Two recorded histograms (one with a budget, tail past 10 s) and an empty one.
LatencyReport SampleReport() {
  LatencyHistogram wakeup(200 * kUs), plan;
  std::mt19937_64 rng(3);
  std::lognormal_distribution<double> lognormal(std::log(30e3), 0.8);
  for (int i = 0; i < 50'000; ++i) wakeup.Record(static_cast<std::int64_t>(lognormal(rng)));
  for (std::int64_t v : {40 * kMs, 95 * kMs, 120 * kMs, 2'500 * kMs, 12'345'678'901}) plan.Record(v);
  const LatencyHistogram empty;
  LatencyReport report;
  report.entries.push_back(MakeLatencyEntry("cycle_wakeup", "sleep end minus deadline", wakeup));
  report.entries.push_back(MakeLatencyEntry("plan", "one planner call", plan, "ms"));
  report.entries.push_back(MakeLatencyEntry("unused", "", empty));
  return report;
}

TEST(LatencyReport, JsonRoundTripsExactly) {
  const fs::path dir = TempDir("latency-json");
  const LatencyReport report = SampleReport();
  WriteLatencyJson(report, dir / "latency.json");
  EXPECT_EQ(ReadLatencyJson(dir / "latency.json"), report);
  EXPECT_NE(ReadText(dir / "latency.json").find("\"p999_us\""), std::string::npos);
  fs::remove_all(dir);
}

TEST(LatencyReport, MarkdownHasOneRowPerEntryInItsUnit) {
  LatencyReport report;
  LatencyEntry fast{"cycle_compute", "", "", {}, {}};
  fast.summary = {1000, 12'999, 20'999, 45'999, 80'999, 99'999, 123'456, 5'000, 17'000, 100 * kUs, 3, 2};
  LatencyEntry slow{"plan|mcts", "", "", {}, {}};
  const std::int64_t tail_ns = 1'500 * kMs;
  slow.summary = {10, 95 * kMs, 120 * kMs, tail_ns, tail_ns, tail_ns, tail_ns, 40 * kMs, 200 * kMs, 0, 0, 0};
  report.entries = {fast, slow};
  EXPECT_EQ(
      LatencyMarkdown(report),
      "| name | count | p50 | p90 | p99 | p99.9 | p99.99 | max | budget | misses | longest miss run |\n"
      "|---|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|\n"
      "| cycle_compute | 1000 | 13.0 µs | 21.0 µs | 46.0 µs | 81.0 µs | 100.0 µs | 123.5 µs | 100.0 µs | 3 | 2 |\n"
      "| plan\\|mcts | 10 | 95.00 ms | 120.00 ms | 1500.00 ms | 1500.00 ms | 1500.00 ms | 1500.00 ms | none | 0 | 0 "
      "|\n");
  const std::string md = LatencyMarkdown(SampleReport());
  EXPECT_EQ(std::count(md.begin(), md.end(), '\n'), 2 + 3);
  EXPECT_NE(md.find("\n| unused | 0 | - | - | - | - | - | - | none | 0 | 0 |\n"), std::string::npos);
}

TEST(LatencyReport, DisplayUnitIsTheEntrysOrFollowsP99) {
  LatencyEntry e;
  e.summary.p99_ns = 999'999;
  EXPECT_EQ(LatencyDisplayUnit(e), "us");
  e.summary.p99_ns = 1'000'000;
  EXPECT_EQ(LatencyDisplayUnit(e), "ms");
  e.unit = "us";
  EXPECT_EQ(LatencyDisplayUnit(e), "us");
}

TEST(LatencyReport, MalformedFilesAreNamedWithTheKey) {
  const fs::path dir = TempDir("latency-bad");
  const std::string file = (dir / "latency.json").string();
  EXPECT_EQ(ErrorOf([&] { ReadLatencyJson(file); }), file + ": cannot open");
  WriteText(file, "{\"version\": 1, \"entries\": [");
  EXPECT_EQ(ErrorOf([&] { ReadLatencyJson(file); }), file + ": not valid JSON (at byte 28)");
  WriteText(file, "[]");
  EXPECT_EQ(ErrorOf([&] { ReadLatencyJson(file); }), file + ": (top level): expected an object");
  WriteText(file, R"({"version": 2, "entries": []})");
  EXPECT_EQ(ErrorOf([&] { ReadLatencyJson(file); }), file + ": version: expected 1");
  WriteText(file, R"({"version": 1})");
  EXPECT_EQ(ErrorOf([&] { ReadLatencyJson(file); }), file + ": entries: missing");

  // One good entry's text with one key changed at a time.
  WriteLatencyJson(SampleReport(), file);
  const std::string good = ReadText(file);
  const auto with = [&](const std::string& from, const std::string& to) {
    std::string text = good;
    text.replace(text.find(from), from.size(), to);
    WriteText(file, text);
    return ErrorOf([&] { ReadLatencyJson(file); });
  };
  EXPECT_EQ(with("\"p99_us\"", "\"p98_us\""), file + ": entries[0]: unknown key 'p98_us'");
  EXPECT_EQ(with("\"p99_us\": ", "\"p99_us\": -"), file + ": entries[0].p99_us: expected a non-negative number");
  EXPECT_EQ(with("\"name\": \"plan\"", "\"name\": 3"), file + ": entries[1].name: expected a string");
  EXPECT_EQ(with("\"unit\": \"ms\"", "\"unit\": \"s\""), file + ": entries[1].unit: expected \"us\", \"ms\" or \"\"");
  EXPECT_EQ(with("\"misses\": ", "\"misses\": 0.5, \"x\": "), file + ": entries[0]: unknown key 'x'");
  EXPECT_EQ(with("\"count\": 50000", "\"count\": 5e4"), file + ": entries[0].count: expected a non-negative integer");
  EXPECT_EQ(with("\"buckets\": [", "\"buckets\": [7, "),
            file + ": entries[0].buckets[0]: expected [lower_us, upper_us, count]");
  fs::remove_all(dir);
}

}  // namespace
}  // namespace foresight::rt
