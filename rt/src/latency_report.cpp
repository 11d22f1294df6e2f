#include "foresight/rt/latency_report.hpp"

#include <nlohmann/json.hpp>

#include <cmath>
#include <cstdio>
#include <fstream>
#include <sstream>
#include <stdexcept>

namespace foresight::rt {
namespace {

using nlohmann::json;

constexpr int kVersion = 1;
constexpr double kMaxMicros = 9.2e15;  // below INT64_MAX nanoseconds

double Micros(std::int64_t ns) { return static_cast<double>(ns) / 1000.0; }

// One entry's fields in reading order (the buckets apart).
nlohmann::ordered_json EntryFields(const LatencyEntry& e) {
  const LatencySummary& s = e.summary;
  return {{"name", e.name},
          {"description", e.description},
          {"unit", e.unit},
          {"count", s.count},
          {"min_us", Micros(s.min_ns)},
          {"mean_us", Micros(s.mean_ns)},
          {"p50_us", Micros(s.p50_ns)},
          {"p90_us", Micros(s.p90_ns)},
          {"p99_us", Micros(s.p99_ns)},
          {"p999_us", Micros(s.p999_ns)},
          {"p9999_us", Micros(s.p9999_ns)},
          {"max_us", Micros(s.max_ns)},
          {"budget_us", Micros(s.budget_ns)},
          {"misses", s.misses},
          {"longest_miss_run", s.longest_miss_run}};
}

// The document, indented by hand so that each bucket takes one line.
std::string LatencyJsonText(const LatencyReport& report) {
  std::string text = "{\n  \"version\": " + std::to_string(kVersion) + ",\n  \"entries\": [";
  for (std::size_t i = 0; i < report.entries.size(); ++i) {
    const LatencyEntry& e = report.entries[i];
    text += i == 0 ? "\n    {" : ",\n    {";
    const nlohmann::ordered_json fields = EntryFields(e);
    for (const auto& [key, value] : fields.items()) text += "\n      " + json(key).dump() + ": " + value.dump() + ",";
    text += "\n      \"buckets\": [";
    for (std::size_t b = 0; b < e.buckets.size(); ++b) {
      const LatencyBucket& bucket = e.buckets[b];
      text += (b == 0 ? "\n        " : ",\n        ") +
              json::array({Micros(bucket.lower_ns), Micros(bucket.upper_ns), bucket.count}).dump();
    }
    text += e.buckets.empty() ? "]\n    }" : "\n      ]\n    }";
  }
  text += report.entries.empty() ? "]\n}\n" : "\n  ]\n}\n";
  return text;
}

// Strict reading with errors "FILE: KEY: problem".
class LatencyJsonReader {
 public:
  explicit LatencyJsonReader(std::string file) : file_(std::move(file)) {}

  [[noreturn]] void Fail(const std::string& key, const std::string& problem) const {
    throw std::runtime_error(file_ + ": " + key + ": " + problem);
  }
  const json& Field(const json& object, const std::string& where, const char* key) const {
    const auto it = object.find(key);
    if (it == object.end()) Fail(Join(where, key), "missing");
    return *it;
  }
  void Keys(const json& object, const std::string& where, std::initializer_list<const char*> keys) const {
    if (!object.is_object()) Fail(where, "expected an object");
    for (const auto& [key, value] : object.items()) {
      bool known = false;
      for (const char* k : keys) known = known || key == k;
      if (!known) Fail(where, "unknown key '" + key + "'");
    }
  }
  std::string String(const json& object, const std::string& where, const char* key) const {
    const json& v = Field(object, where, key);
    if (!v.is_string()) Fail(Join(where, key), "expected a string");
    return v.get<std::string>();
  }
  std::uint64_t Count(const json& v, const std::string& key) const {
    if (!v.is_number_unsigned()) Fail(key, "expected a non-negative integer");
    return v.get<std::uint64_t>();
  }
  std::int64_t Nanos(const json& v, const std::string& key) const {
    if (!v.is_number() || !std::isfinite(v.get<double>()) || v.get<double>() < 0.0 || v.get<double>() > kMaxMicros) {
      Fail(key, "expected a non-negative number");
    }
    return std::llround(v.get<double>() * 1000.0);
  }
  std::int64_t NanosField(const json& object, const std::string& where, const char* key) const {
    return Nanos(Field(object, where, key), Join(where, key));
  }
  static std::string Join(const std::string& where, const char* key) { return where.empty() ? key : where + "." + key; }

 private:
  std::string file_;
};

LatencyEntry ReadEntry(const LatencyJsonReader& r, const json& j, const std::string& where) {
  r.Keys(j, where,
         {"name", "description", "unit", "count", "min_us", "mean_us", "p50_us", "p90_us", "p99_us", "p999_us",
          "p9999_us", "max_us", "budget_us", "misses", "longest_miss_run", "buckets"});
  // Names and the unit.
  LatencyEntry e;
  e.name = r.String(j, where, "name");
  e.description = r.String(j, where, "description");
  e.unit = r.String(j, where, "unit");
  if (!e.unit.empty() && e.unit != "us" && e.unit != "ms") r.Fail(where + ".unit", "expected \"us\", \"ms\" or \"\"");
  // The summary.
  LatencySummary& s = e.summary;
  s.count = r.Count(r.Field(j, where, "count"), where + ".count");
  s.min_ns = r.NanosField(j, where, "min_us");
  s.mean_ns = r.NanosField(j, where, "mean_us");
  s.p50_ns = r.NanosField(j, where, "p50_us");
  s.p90_ns = r.NanosField(j, where, "p90_us");
  s.p99_ns = r.NanosField(j, where, "p99_us");
  s.p999_ns = r.NanosField(j, where, "p999_us");
  s.p9999_ns = r.NanosField(j, where, "p9999_us");
  s.max_ns = r.NanosField(j, where, "max_us");
  s.budget_ns = r.NanosField(j, where, "budget_us");
  s.misses = r.Count(r.Field(j, where, "misses"), where + ".misses");
  s.longest_miss_run = r.Count(r.Field(j, where, "longest_miss_run"), where + ".longest_miss_run");
  // The buckets, each [lower_us, upper_us, count].
  const json& buckets = r.Field(j, where, "buckets");
  if (!buckets.is_array()) r.Fail(where + ".buckets", "expected an array");
  for (std::size_t i = 0; i < buckets.size(); ++i) {
    const std::string key = where + ".buckets[" + std::to_string(i) + "]";
    const json& b = buckets[i];
    if (!b.is_array() || b.size() != 3) r.Fail(key, "expected [lower_us, upper_us, count]");
    const LatencyBucket bucket{r.Nanos(b[0], key + "[0]"), r.Nanos(b[1], key + "[1]"), r.Count(b[2], key + "[2]")};
    if (bucket.upper_ns < bucket.lower_ns) r.Fail(key, "upper_us is below lower_us");
    e.buckets.push_back(bucket);
  }
  return e;
}

// A time in the row's unit: µs with one decimal, ms with two.
std::string Time(std::int64_t ns, bool ms) {
  char text[48];
  if (ms) {
    std::snprintf(text, sizeof(text), "%.2f ms", static_cast<double>(ns) / 1e6);
  } else {
    std::snprintf(text, sizeof(text), "%.1f µs", static_cast<double>(ns) / 1e3);
  }
  return text;
}

std::string Cell(const std::string& text) {
  std::string escaped;
  for (const char c : text) {
    if (c == '|') escaped += '\\';
    escaped += c;
  }
  return escaped;
}

}  // namespace

LatencyEntry MakeLatencyEntry(std::string name, std::string description, const LatencyHistogram& histogram,
                              std::string unit) {
  return {std::move(name), std::move(description), std::move(unit), histogram.Snapshot(), histogram.NonEmptyBuckets()};
}

std::string_view LatencyDisplayUnit(const LatencyEntry& entry) {
  if (!entry.unit.empty()) return entry.unit;
  return entry.summary.p99_ns >= LatencyHistogram::kLinearLimitNs ? "ms" : "us";
}

void WriteLatencyJson(const LatencyReport& report, const std::filesystem::path& path) {
  std::ofstream out(path);
  if (!out) throw std::runtime_error(path.string() + ": cannot open for writing");
  out << LatencyJsonText(report);
  out.close();
  if (!out) throw std::runtime_error(path.string() + ": write failed");
}

LatencyReport ReadLatencyJson(const std::filesystem::path& path) {
  // The text, parsed.
  const std::string file = path.string();
  std::ifstream in(path);
  if (!in) throw std::runtime_error(file + ": cannot open");
  std::stringstream text;
  text << in.rdbuf();
  json j;
  try {
    j = json::parse(text.str());
  } catch (const json::parse_error& e) {
    throw std::runtime_error(file + ": not valid JSON (at byte " + std::to_string(e.byte) + ")");
  }
  // The document, key by key.
  const LatencyJsonReader r(file);
  if (!j.is_object()) r.Fail("(top level)", "expected an object");
  r.Keys(j, "(top level)", {"version", "entries"});
  const json& version = r.Field(j, "", "version");
  if (!version.is_number_integer() || version.get<std::int64_t>() != kVersion) {
    r.Fail("version", "expected " + std::to_string(kVersion));
  }
  const json& entries = r.Field(j, "", "entries");
  if (!entries.is_array()) r.Fail("entries", "expected an array");
  LatencyReport report;
  for (std::size_t i = 0; i < entries.size(); ++i) {
    report.entries.push_back(ReadEntry(r, entries[i], "entries[" + std::to_string(i) + "]"));
  }
  return report;
}

std::string LatencyMarkdown(const LatencyReport& report) {
  std::string md =
      "| name | count | p50 | p90 | p99 | p99.9 | p99.99 | max | budget | misses | longest miss run |\n"
      "|---|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|\n";
  for (const LatencyEntry& e : report.entries) {
    const LatencySummary& s = e.summary;
    // Times in the row's unit; "-" where there were no samples.
    const bool ms = LatencyDisplayUnit(e) == "ms";
    const auto time = [&](std::int64_t ns) { return s.count == 0 ? std::string("-") : Time(ns, ms); };
    md += "| " + Cell(e.name) + " | " + std::to_string(s.count) + " | " + time(s.p50_ns) + " | " + time(s.p90_ns) +
          " | " + time(s.p99_ns) + " | " + time(s.p999_ns) + " | " + time(s.p9999_ns) + " | " + time(s.max_ns) + " | " +
          (s.budget_ns > 0 ? Time(s.budget_ns, ms) : std::string("none")) + " | " + std::to_string(s.misses) + " | " +
          std::to_string(s.longest_miss_run) + " |\n";
  }
  return md;
}

}  // namespace foresight::rt
