#include "foresight/bench/rt_bench.hpp"

#include "foresight/models/random.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <numeric>
#include <stdexcept>
#include <string>

namespace foresight::bench {
namespace {

// What cyclictest 2.4 writes with -t1 -h 6 --histfile (bins 0-5 us), one overflow.
constexpr const char* kHistfile =
    "# Histogram\n"
    "000000 000000\n"
    "000001 000000\n"
    "000002 000003\n"
    "000003 000005\n"
    "000004 000000\n"
    "000005 000001\n"
    "# Total: 000000009\n"
    "# Min Latencies: 00002\n"
    "# Avg Latencies: 00003\n"
    "# Max Latencies: 00017\n"
    "# Histogram Overflows: 00001\n"
    "# Histogram Overflow at cycle number:\n"
    "# Thread 0: 00004\n";

std::string ParseError(const std::string& text) {
  try {
    ParseCyclictestHistogram(text, "h.txt");
  } catch (const std::runtime_error& e) {
    return e.what();
  }
  return "no error";
}

TEST(ParseCyclictestHistogram, ReadsBinsAndOverflows) {
  const CyclictestHistogram h = ParseCyclictestHistogram(kHistfile, "h.txt");
  EXPECT_EQ(h.counts, (std::vector<std::int64_t>{0, 0, 3, 5, 0, 1}));
  EXPECT_EQ(h.overflows, 1);
  // Overflows count as the first latency past the last bin.
  EXPECT_EQ(HistogramSamples(h), (std::vector<std::int32_t>{2, 2, 2, 3, 3, 3, 3, 3, 5, 6}));
}

TEST(ParseCyclictestHistogram, NamesTheLineAndWhatWasExpected) {
  EXPECT_EQ(ParseError("000000 000001\n000002 000001\n"), "h.txt:2: expected bin 1, got 2");
  EXPECT_EQ(ParseError("000000 000001 000004\n"),
            "h.txt:1: expected '<latency us> <count>' (one thread: cyclictest -t1), got '000000 000001 000004'");
  EXPECT_EQ(ParseError("000000 000001\n# Total: 000000002\n"),
            "h.txt:2: '# Total: 2' does not match the 1 samples in the bins");
  EXPECT_EQ(
      ParseError("000000 000001\n# Total: 000000001 000000001\n"),
      "h.txt:2: expected one number after 'Total:' (one thread: cyclictest -t1), got '# Total: 000000001 000000001'");
  EXPECT_EQ(
      ParseError("cyclictest: invalid option -- 'n'\n"),
      "h.txt:1: expected '<latency us> <count>' (one thread: cyclictest -t1), got 'cyclictest: invalid option -- 'n''");
  EXPECT_EQ(ParseError("# Histogram\n"), "h.txt:1: no histogram lines (was cyclictest run with -h and --histfile?)");
}

TEST(NearestRankPercentile, IsTheSmallestSampleWithAtLeastQBelow) {
  std::vector<std::int32_t> s(1000);
  std::iota(s.begin(), s.end(), 1);
  EXPECT_EQ(NearestRankPercentile(s, 99.9), 999);
  EXPECT_EQ(NearestRankPercentile(s, 99.0), 990);
  EXPECT_EQ(NearestRankPercentile(s, 50.0), 500);
  EXPECT_EQ(NearestRankPercentile(s, 100.0), 1000);
  EXPECT_EQ(NearestRankPercentile(s, 0.01), 1);
  std::vector<std::int32_t> few = {7, 3, 9};
  EXPECT_EQ(NearestRankPercentile(few, 99.9), 9);
  EXPECT_EQ(NearestRankPercentile(few, 50.0), 7);
  std::vector<std::int32_t> none;
  EXPECT_THROW(NearestRankPercentile(none, 50.0), std::invalid_argument);
  EXPECT_THROW(NearestRankPercentile(few, 0.0), std::invalid_argument);
}

std::vector<std::vector<std::int32_t>> UniformBlocks(int blocks, int per_block, int max, std::uint64_t key) {
  models::RandomStream rng(key);
  std::vector<std::vector<std::int32_t>> b(static_cast<std::size_t>(blocks));
  for (auto& block : b) {
    for (int i = 0; i < per_block; ++i)
      block.push_back(static_cast<std::int32_t>(rng.Below(static_cast<std::uint64_t>(max) + 1)));
  }
  return b;
}

TEST(PairedBlockBootstrap, ExactRatioWhenOneSideIsTheOtherScaled) {
  // Ours are cyclictest's doubled, block by block: every resample's ratio is exactly 2.
  const auto theirs = UniformBlocks(8, 500, 100, 1);
  auto ours = theirs;
  for (auto& block : ours) {
    for (auto& v : block) v = 2 * v;
  }
  const RatioInterval r = PairedBlockBootstrap(ours, theirs, 99.9, 500, 7);
  EXPECT_DOUBLE_EQ(r.ratio, 2.0);
  EXPECT_DOUBLE_EQ(r.lo, 2.0);
  EXPECT_DOUBLE_EQ(r.hi, 2.0);
}

TEST(PairedBlockBootstrap, IntervalCoversAKnownRatioAndIsSeeded) {
  // Ours uniform on 0..2000, theirs on 0..1000: the p99.9 ratio is 2 up to sampling noise.
  const auto ours = UniformBlocks(20, 1000, 2000, 2);
  const auto theirs = UniformBlocks(20, 1000, 1000, 3);
  const RatioInterval r = PairedBlockBootstrap(ours, theirs, 99.9, 2000, 11);
  EXPECT_NEAR(r.ratio, 2.0, 0.02);
  EXPECT_LT(r.lo, r.hi);
  EXPECT_LE(r.lo, 2.0);
  EXPECT_GE(r.hi, 2.0);
  EXPECT_GT(r.lo, 1.9);
  EXPECT_LT(r.hi, 2.1);
  const RatioInterval again = PairedBlockBootstrap(ours, theirs, 99.9, 2000, 11);
  EXPECT_EQ(again.lo, r.lo);
  EXPECT_EQ(again.hi, r.hi);
}

TEST(PairedBlockBootstrap, RefusesUnpairedOrEmptyBlocks) {
  const auto three = UniformBlocks(3, 10, 10, 4), two = UniformBlocks(2, 10, 10, 5);
  try {
    PairedBlockBootstrap(three, two, 99.9, 100, 1);
    FAIL();
  } catch (const std::invalid_argument& e) {
    EXPECT_STREQ(e.what(), "block bootstrap: expected equal, non-zero numbers of blocks, got 3 and 2");
  }
  auto hollow = three;
  hollow[1].clear();
  try {
    PairedBlockBootstrap(hollow, three, 99.9, 100, 1);
    FAIL();
  } catch (const std::invalid_argument& e) {
    EXPECT_STREQ(e.what(), "block bootstrap: block 1 is empty");
  }
}

TEST(BlockPhasesUs, OnePhaseInEachSliceOfThePeriodInASeededOrder) {
  const std::vector<int> phases = BlockPhasesUs(5, 4000, 1);
  ASSERT_EQ(phases.size(), 5u);
  std::vector<int> sorted = phases;
  std::sort(sorted.begin(), sorted.end());
  for (int k = 0; k < 5; ++k) {
    EXPECT_GE(sorted[static_cast<std::size_t>(k)], 800 * k);
    EXPECT_LT(sorted[static_cast<std::size_t>(k)], 800 * (k + 1));
  }
  EXPECT_NE(phases, sorted);  // not in slice order
  EXPECT_EQ(BlockPhasesUs(5, 4000, 1), phases);
  EXPECT_NE(BlockPhasesUs(5, 4000, 2), phases);
  EXPECT_THROW(BlockPhasesUs(0, 4000, 1), std::invalid_argument);
}

TEST(RunRtBench, NamesThePackageOfAMissingProgram) {
  RtBenchOptions o;
  o.cyclictest = "no-such-cyclictest";
  try {
    RunRtBench(o);
    FAIL();
  } catch (const std::runtime_error& e) {
    EXPECT_STREQ(e.what(),
                 "bench rt: no-such-cyclictest not found on PATH: install the rt-tests package "
                 "(apt-get install rt-tests, or scripts/install-deps)");
  }
  o.cyclictest = "/bin/sh";
  o.stress_ng = "no-such-stress-ng";
  try {
    RunRtBench(o);
    FAIL();
  } catch (const std::runtime_error& e) {
    EXPECT_STREQ(e.what(),
                 "bench rt: no-such-stress-ng not found on PATH: install the stress-ng package "
                 "(apt-get install stress-ng, or scripts/install-deps)");
  }
}

}  // namespace
}  // namespace foresight::bench
