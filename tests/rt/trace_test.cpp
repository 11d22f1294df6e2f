#include "foresight/rt/trace.hpp"

#include "alloc_counter.hpp"
#include "test_files.hpp"

#include <gtest/gtest.h>
#include <unistd.h>
#include <nlohmann/json.hpp>

#include <atomic>
#include <filesystem>
#include <fstream>
#include <map>
#include <stdexcept>
#include <string>
#include <thread>
#include <vector>

namespace foresight::rt {
namespace {

using foresight::testing::ErrorOf;
using foresight::testing::TempDir;

namespace fs = std::filesystem;
using nlohmann::json;

json ReadJson(const fs::path& path) {
  std::ifstream in(path);
  return json::parse(in);
}

// The checks a trace viewer relies on, per tid: B/E balanced in order with non-decreasing
// timestamps, X durations >= 0, every event's thread named. Returns what is wrong, or "".
std::string TraceProblems(const json& trace) {
  if (!trace.contains("traceEvents") || !trace["traceEvents"].is_array()) return "no traceEvents array";
  if (trace.value("displayTimeUnit", "") != "ns") return "displayTimeUnit is not ns";
  std::map<std::int64_t, std::string> names;
  std::map<std::int64_t, std::vector<std::string>> open;
  std::map<std::int64_t, double> last_be_us;
  for (const json& e : trace["traceEvents"]) {
    const std::string ph = e.at("ph").get<std::string>();
    const std::int64_t tid = e.at("tid").get<std::int64_t>();
    if (e.at("pid").get<std::int64_t>() != 1) return "pid is not 1";
    if (ph == "M") {
      if (e.at("name") == "thread_name") names[tid] = e.at("args").at("name").get<std::string>();
      continue;
    }
    if (!names.contains(tid)) return "tid " + std::to_string(tid) + " has no thread_name before its events";
    const double ts_us = e.at("ts").get<double>();
    if (ph == "B" || ph == "E") {
      if (last_be_us.contains(tid) && ts_us < last_be_us[tid])
        return "B/E timestamps go back on tid " + std::to_string(tid);
      last_be_us[tid] = ts_us;
      if (ph == "B") {
        open[tid].push_back(e.at("name").get<std::string>());
      } else if (open[tid].empty()) {
        return "an E with no B on tid " + std::to_string(tid);
      } else {
        open[tid].pop_back();
      }
    } else if (ph == "X") {
      if (e.at("dur").get<double>() < 0.0) return "an X with negative dur";
    } else if (ph != "i" && ph != "C") {
      return "unexpected phase " + ph;
    }
  }
  for (const auto& [tid, stack] : open) {
    if (!stack.empty()) return "a B left open on tid " + std::to_string(tid);
  }
  return "";
}

TEST(TraceRing, AFullRingDropsAndCountsAndKeepsWhatItHolds) {
  TraceRing ring(5);
  EXPECT_EQ(ring.capacity(), 8u);  // rounded up to a power of two
  for (std::int64_t i = 0; i < 8; ++i) EXPECT_TRUE(ring.Push({TraceKind::kInstant, "i", i, 0, i}));
  EXPECT_FALSE(ring.Push({TraceKind::kInstant, "late", 100, 0, 100}));
  EXPECT_FALSE(ring.Counter("late", 101));
  EXPECT_EQ(ring.dropped(), 2u);
  // Nothing unread was overwritten; a slot freed takes the next record.
  TraceRecord r;
  ASSERT_TRUE(ring.TryPop(&r));
  EXPECT_EQ(r.arg, 0);
  EXPECT_TRUE(ring.Push({TraceKind::kInstant, "next", 8, 0, 8}));
  std::vector<TraceRecord> out;
  EXPECT_EQ(ring.DrainInto(out), 8u);
  ASSERT_EQ(out.size(), 8u);
  for (std::size_t i = 0; i < out.size(); ++i) EXPECT_EQ(out[i].arg, static_cast<std::int64_t>(i + 1));
  EXPECT_FALSE(ring.TryPop(&r));
  EXPECT_EQ(ring.dropped(), 2u);
}

TEST(TraceRing, RefusesAZeroOrHugeCapacity) {
  EXPECT_EQ(ErrorOf([] { TraceRing ring(0); }), "TraceRing: capacity is 0, expected 1 to 2^30 records");
  EXPECT_EQ(ErrorOf([] { TraceRing ring(std::size_t{1} << 31); }),
            "TraceRing: capacity is 2147483648, expected 1 to 2^30 records");
}

TEST(TraceRing, PushAndTheShorthandsAllocateNothing) {
  TraceRing ring(1024);
  TraceRecord r;
  const testing::AllocationGuard guard;
  for (std::int64_t i = 0; i < 10'000; ++i) {
    {
      const TraceScope scope(ring, "scope", i);
      ring.Begin("phase", i);
      ring.Instant("tick");
      ring.Counter("queue", i);
      ring.End("phase");
    }
    while (ring.TryPop(&r)) {
    }
  }
  for (int i = 0; i < 2000; ++i) ring.Instant("full");  // into a full ring too
  EXPECT_EQ(guard.count(), 0u);
  EXPECT_EQ(ring.dropped(), 2000u - 1024u);
}

// One writer pushes while one reader pops and drains: what was accepted arrives whole, once,
// in order; the rest was counted as dropped. Run under TSan by the tsan preset.
TEST(TraceRing, AWriterAndAReaderThreadLoseNothingAccepted) {
  TraceRing ring(256);
  constexpr std::int64_t kRecords = 400'000;
  std::int64_t accepted = 0;
  std::atomic<bool> done{false};
  std::thread writer([&] {
    for (std::int64_t i = 0; i < kRecords; ++i)
      accepted += ring.Push({TraceKind::kComplete, "w", 3 * i, 7 * i, i}) ? 1 : 0;
    done.store(true, std::memory_order_release);
  });
  std::int64_t received = 0, last = -1, bad = 0;
  std::vector<TraceRecord> batch;
  auto check = [&](const TraceRecord& r) {
    bad += (r.arg <= last || r.ts_ns != 3 * r.arg || r.dur_ns != 7 * r.arg || r.kind != TraceKind::kComplete) ? 1 : 0;
    last = r.arg;
    ++received;
  };
  // Pops and drains by turns; once the writer is done, one more turn takes the rest.
  for (int round = 0;; ++round) {
    const bool writer_done = done.load(std::memory_order_acquire);
    if (round % 2 == 0) {
      TraceRecord r;
      while (ring.TryPop(&r)) check(r);
    } else {
      batch.clear();
      ring.DrainInto(batch);
      for (const TraceRecord& r : batch) check(r);
    }
    if (writer_done) break;
  }
  writer.join();
  EXPECT_EQ(bad, 0);
  EXPECT_EQ(received, accepted);
  EXPECT_EQ(static_cast<std::uint64_t>(received) + ring.dropped(), static_cast<std::uint64_t>(kRecords));
  RecordProperty("dropped", std::to_string(ring.dropped()));
}

TEST(TraceWriter, WritesValidChromeTraceEvents) {
  const fs::path dir = TempDir("trace");
  TraceRing cycle(64), mission(64);
  TraceWriter writer;
  writer.Register(cycle, "cycle \"rt\"", 101);
  writer.Register(mission, "mission", 102);
  // The cycle: nested B/E, an X, an instant, a counter; the mission: a B left open, a stray E
  // (its B dropped), an X pushed after a later B (records arrive in push order, not time order).
  cycle.Push({TraceKind::kBegin, "cycle", 1'000'000, 0, 7});
  cycle.Push({TraceKind::kBegin, "read", 1'000'500, 0, 0});
  cycle.Push({TraceKind::kEnd, "read", 1'002'250, 0, 0});
  cycle.Push({TraceKind::kComplete, "write", 1'003'000, 1'500, 0});
  cycle.Push({TraceKind::kInstant, "overrun", 1'004'000, 0, 0});
  cycle.Push({TraceKind::kCounter, "queue", 1'004'500, 0, 12});
  cycle.Push({TraceKind::kEnd, "cycle", 1'005'000, 0, 0});
  mission.Push({TraceKind::kEnd, "stray", 2'000'000, 0, 0});
  mission.Push({TraceKind::kBegin, "plan", 2'100'000, 0, 0});
  mission.Push({TraceKind::kComplete, "observe", 2'050'000, 400'000, 3});
  EXPECT_EQ(writer.Drain(), 10u);
  EXPECT_EQ(writer.event_count(), 10u);
  writer.WriteChromeJson(dir / "trace.json");

  const json trace = ReadJson(dir / "trace.json");
  EXPECT_EQ(TraceProblems(trace), "");
  EXPECT_EQ(trace["otherData"]["dropped_records"], 0);
  std::map<std::string, json> by_name;
  std::map<std::int64_t, std::string> thread_names;
  int ends = 0;
  for (const json& e : trace["traceEvents"]) {
    const std::string ph = e["ph"].get<std::string>();
    if (ph == "M" && e["name"] == "thread_name") {
      thread_names[e["tid"].get<std::int64_t>()] = e["args"]["name"].get<std::string>();
    }
    if (ph == "E") ++ends;
    if (ph != "M" && ph != "E") by_name[e["name"].get<std::string>()] = e;
  }
  EXPECT_EQ(thread_names, (std::map<std::int64_t, std::string>{{101, "cycle \"rt\""}, {102, "mission"}}));
  EXPECT_EQ(ends, 3);  // read, cycle and plan's added one; the stray E is left out
  // Microseconds with the nanoseconds kept; arguments where given.
  EXPECT_EQ(by_name["cycle"]["ts"], 1000.0);
  EXPECT_EQ(by_name["cycle"]["args"]["arg"], 7);
  EXPECT_EQ(by_name["read"]["ts"], 1000.5);
  EXPECT_EQ(by_name["write"]["ph"], "X");
  EXPECT_EQ(by_name["write"]["dur"], 1.5);
  EXPECT_EQ(by_name["overrun"]["ph"], "i");
  EXPECT_EQ(by_name["overrun"]["s"], "t");
  EXPECT_EQ(by_name["queue"]["ph"], "C");
  EXPECT_EQ(by_name["queue"]["args"]["value"], 12);
  EXPECT_EQ(by_name["observe"]["args"]["arg"], 3);
  EXPECT_FALSE(by_name["read"].contains("args"));
  // The open "plan" ends at the mission thread's last timestamp: the end of "observe".
  const json& last = trace["traceEvents"].back();
  EXPECT_EQ(last["ph"], "E");
  EXPECT_EQ(last["tid"], 102);
  EXPECT_EQ(last["ts"], 2450.0);
  fs::remove_all(dir);
}

TEST(TraceWriter, NamesTheFileItCannotWriteAndRefusesRingsTwice) {
  TraceRing ring(4), other(4);
  TraceWriter writer;
  writer.Register(ring, "cycle", 1);
  EXPECT_EQ(ErrorOf([&] { writer.Register(ring, "again", 2); }),
            "TraceWriter::Register: the ring of thread 'cycle' is registered already (as 'again')");
  EXPECT_EQ(ErrorOf([&] { writer.Unregister(other); }), "TraceWriter::Unregister: the ring is not registered");
  const fs::path bad = fs::temp_directory_path() / "foresight-no-such-folder" / "trace.json";
  EXPECT_EQ(ErrorOf([&] { writer.WriteChromeJson(bad); }),
            bad.string() + ": cannot open for writing: No such file or directory");
}

// Threads register their own rings and trace while the drainer drains; one thread ends and
// unregisters before the trace is written. Run under TSan by the tsan preset.
TEST(TraceWriter, DrainsRingsOfRunningThreads) {
  const fs::path dir = TempDir("trace-threads");
  TraceWriter writer;
  constexpr int kThreads = 3, kCycles = 20'000;
  std::atomic<int> finished{0};
  std::atomic<std::uint64_t> dropped{0};
  std::vector<std::thread> threads;
  threads.reserve(kThreads);
  for (int t = 0; t < kThreads; ++t) {
    threads.emplace_back([&, t] {
      TraceRing ring(512);
      writer.Register(ring, "worker " + std::to_string(t), CurrentThreadId());
      for (int i = 0; i < kCycles; ++i) {
        const TraceScope scope(ring, "cycle", i);
        ring.Begin("work");
        ring.Counter("i", i);
        ring.End("work");
      }
      ring.Begin("left open");
      writer.Unregister(ring);
      dropped.fetch_add(ring.dropped());
      finished.fetch_add(1);
    });
  }
  while (finished.load() < kThreads) writer.Drain();
  for (std::thread& t : threads) t.join();
  EXPECT_EQ(writer.event_count() + writer.dropped(), std::size_t{kThreads} * (4 * kCycles + 1));
  EXPECT_EQ(writer.dropped(), dropped.load());
  RecordProperty("dropped", std::to_string(writer.dropped()));
  writer.WriteChromeJson(dir / "trace.json");
  const json trace = ReadJson(dir / "trace.json");
  EXPECT_EQ(TraceProblems(trace), "");
  EXPECT_EQ(trace["otherData"]["dropped_records"], dropped.load());
  fs::remove_all(dir);
}

}  // namespace
}  // namespace foresight::rt
