#include "foresight/rt/latency_histogram.hpp"

#include "alloc_counter.hpp"
#include "test_files.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <atomic>
#include <cmath>
#include <functional>
#include <limits>
#include <random>
#include <stdexcept>
#include <string>
#include <thread>
#include <vector>

namespace foresight::rt {
namespace {

using foresight::testing::ErrorOf;

constexpr std::int64_t kUs = 1000, kMs = 1'000'000, kS = 1'000'000'000;

// The true percentile at the rank Snapshot uses: ceil(q·n), at least 1.
std::int64_t Reference(const std::vector<std::int64_t>& sorted, std::uint64_t num, std::uint64_t den) {
  const std::uint64_t n = sorted.size();
  const std::uint64_t rank = std::max<std::uint64_t>(1, (n * num + den - 1) / den);
  return sorted[rank - 1];
}

// A reported percentile is at or above the true one, at most its bucket's upper edge, never
// above max.
void ExpectWithinBucket(std::int64_t reported, std::int64_t truth, std::int64_t max_ns, const char* what) {
  EXPECT_GE(reported, truth) << what;
  EXPECT_LE(reported, max_ns) << what;
  EXPECT_LE(reported, LatencyHistogram::BucketUpperNs(LatencyHistogram::BucketIndex(truth))) << what;
  // The resolution that promises: 1 µs below 1 ms, 1/64 of the value above, up to 10 s.
  if (truth < 10 * kS) {
    EXPECT_LE(reported - truth, std::max<std::int64_t>(kUs, truth / 64)) << what;
  }
}

TEST(LatencyHistogram, BucketsAreContiguousAndAsFineAsPromised) {
  EXPECT_EQ(LatencyHistogram::BucketLowerNs(0), 0);
  EXPECT_EQ(LatencyHistogram::BucketUpperNs(999), kMs);
  EXPECT_EQ(LatencyHistogram::BucketLowerNs(1000), kMs);
  EXPECT_EQ(LatencyHistogram::BucketUpperNs(LatencyHistogram::kOverflowBucket - 1), 10 * kS);
  EXPECT_EQ(LatencyHistogram::BucketIndex(10 * kS - 1), LatencyHistogram::kOverflowBucket - 1);
  EXPECT_EQ(LatencyHistogram::BucketIndex(10 * kS), LatencyHistogram::kOverflowBucket);
  EXPECT_EQ(LatencyHistogram::BucketIndex(std::numeric_limits<std::int64_t>::max()), LatencyHistogram::kOverflowBucket);
  for (std::size_t i = 0; i + 1 < LatencyHistogram::kBuckets; ++i) {
    const std::int64_t lower = LatencyHistogram::BucketLowerNs(i), upper = LatencyHistogram::BucketUpperNs(i);
    ASSERT_LT(lower, upper) << i;
    ASSERT_EQ(upper, LatencyHistogram::BucketLowerNs(i + 1)) << i;
    ASSERT_EQ(LatencyHistogram::BucketIndex(lower), i);
    ASSERT_EQ(LatencyHistogram::BucketIndex(upper - 1), i);
    if (i < LatencyHistogram::kLinearBuckets) {
      ASSERT_EQ(upper - lower, kUs) << i;
    } else {
      ASSERT_LE(static_cast<double>(upper - lower) / static_cast<double>(lower), 1.0 / 64.0 + 1e-12) << i;
    }
  }
}

TEST(LatencyHistogram, PercentilesMatchASortedReferenceWithinTheBucketResolution) {
  std::mt19937_64 rng(20240611);
  std::uniform_real_distribution<double> unit(0.0, 1.0);
  std::lognormal_distribution<double> lognormal(std::log(50e3), 1.0);
  std::normal_distribution<double> normal(120e3, 15e3);
  // Durations in ns: short uniform, lognormal, a Pareto tail to seconds, and a bimodal mixture
  // whose 1% tail runs from 5 ms to 20 s (the overflow bucket included).
  const std::vector<std::pair<const char*, std::function<double()>>> distributions = {
      {"uniform 0-2 ms", [&] { return unit(rng) * 2e6; }},
      {"lognormal, median 50 us", [&] { return lognormal(rng); }},
      {"pareto from 10 us, alpha 1.1", [&] { return 10e3 * std::pow(1.0 - unit(rng), -1.0 / 1.1); }},
      {"normal 120 us + 1% from 5 ms to 20 s",
       [&] { return unit(rng) < 0.99 ? std::max(0.0, normal(rng)) : 5e6 * std::pow(4000.0, unit(rng)); }},
  };
  for (const auto& [name, draw] : distributions) {
    LatencyHistogram histogram;
    std::vector<std::int64_t> values(200'000);
    for (std::int64_t& v : values) {
      v = static_cast<std::int64_t>(std::min(draw(), 1e12));
      histogram.Record(v);
    }
    std::sort(values.begin(), values.end());
    const LatencySummary s = histogram.Snapshot();
    SCOPED_TRACE(name);
    EXPECT_EQ(s.count, values.size());
    EXPECT_EQ(s.min_ns, values.front());
    EXPECT_EQ(s.max_ns, values.back());
    std::int64_t sum = 0;
    for (const std::int64_t v : values) sum += v;
    EXPECT_EQ(s.mean_ns, sum / static_cast<std::int64_t>(values.size()));
    ExpectWithinBucket(s.p50_ns, Reference(values, 1, 2), s.max_ns, "p50");
    ExpectWithinBucket(s.p90_ns, Reference(values, 9, 10), s.max_ns, "p90");
    ExpectWithinBucket(s.p99_ns, Reference(values, 99, 100), s.max_ns, "p99");
    ExpectWithinBucket(s.p999_ns, Reference(values, 999, 1000), s.max_ns, "p99.9");
    ExpectWithinBucket(s.p9999_ns, Reference(values, 9999, 10000), s.max_ns, "p99.99");
  }
}

TEST(LatencyHistogram, ExactExtremesOverflowAndSmallCounts) {
  LatencyHistogram histogram;
  EXPECT_EQ(histogram.Snapshot(), LatencySummary{});
  histogram.Record(-5);  // a clock step backwards counts as 0
  histogram.Record(1234);
  histogram.Record(25 * kS);
  const LatencySummary s = histogram.Snapshot();
  EXPECT_EQ(s.count, 3u);
  EXPECT_EQ(s.min_ns, 0);
  EXPECT_EQ(s.max_ns, 25 * kS);
  EXPECT_EQ(s.p50_ns, 2000);     // the upper edge of the 1 µs bucket holding 1234 ns
  EXPECT_EQ(s.p90_ns, 25 * kS);  // in the overflow bucket: the exact maximum
  EXPECT_EQ(s.p9999_ns, 25 * kS);
  EXPECT_EQ(s.budget_ns, 0);
  EXPECT_EQ(s.misses, 0u);
  EXPECT_EQ(histogram.bucket_count(LatencyHistogram::kOverflowBucket), 1u);
  const std::vector<LatencyBucket> buckets = histogram.NonEmptyBuckets();
  ASSERT_EQ(buckets.size(), 3u);
  EXPECT_EQ(buckets[0], (LatencyBucket{0, kUs, 1}));
  EXPECT_EQ(buckets[1], (LatencyBucket{kUs, 2 * kUs, 1}));
  EXPECT_EQ(buckets[2], (LatencyBucket{10 * kS, 25 * kS, 1}));  // the overflow bucket ends at max
}

TEST(LatencyHistogram, PercentilesNeverExceedTheMaximum) {
  LatencyHistogram histogram;
  histogram.Record(5 * kMs + 1);  // the bucket [5 ms, 5.0625 ms)
  const LatencySummary s = histogram.Snapshot();
  EXPECT_EQ(s.p50_ns, 5 * kMs + 1);
  EXPECT_EQ(s.p9999_ns, 5 * kMs + 1);
}

TEST(LatencyHistogram, CountsBudgetMissesAndTheLongestRunOfThem) {
  LatencyHistogram histogram(100 * kUs);
  // Misses: 150, 200 | 300, 400, 500 | 101 (100 is on budget, not a miss).
  for (const std::int64_t us : {50, 150, 200, 50, 300, 400, 500, 50, 100, 101, 20}) histogram.Record(us * kUs);
  const LatencySummary s = histogram.Snapshot();
  EXPECT_EQ(s.budget_ns, 100 * kUs);
  EXPECT_EQ(s.misses, 6u);
  EXPECT_EQ(s.longest_miss_run, 3u);
  EXPECT_EQ(s.count, 11u);
}

TEST(LatencyHistogram, RefusesANegativeBudget) {
  EXPECT_EQ(ErrorOf([] { LatencyHistogram h(-1); }), "LatencyHistogram: budget_ns is -1, expected >= 0 (0: no budget)");
}

TEST(LatencyHistogram, MergeSumsTwoThreadsHistograms) {
  LatencyHistogram a(1 * kMs), b(1 * kMs), all(1 * kMs);
  std::mt19937_64 rng(7);
  std::uniform_int_distribution<std::int64_t> value(0, 3 * kMs);
  for (int i = 0; i < 10'000; ++i) {
    const std::int64_t v = value(rng);
    (i % 3 == 0 ? a : b).Record(v);
    all.Record(v);
  }
  LatencyHistogram merged(1 * kMs);
  merged.Merge(a);
  merged.Merge(b);
  LatencySummary expected = all.Snapshot();
  expected.longest_miss_run = std::max(a.Snapshot().longest_miss_run, b.Snapshot().longest_miss_run);
  EXPECT_EQ(merged.Snapshot(), expected);
  EXPECT_EQ(merged.NonEmptyBuckets(), all.NonEmptyBuckets());

  LatencyHistogram other_budget(2 * kMs);
  EXPECT_EQ(ErrorOf([&] { merged.Merge(other_budget); }),
            "LatencyHistogram::Merge: budgets differ (1000000 ns and 2000000 ns)");
}

TEST(LatencyHistogram, RecordAndSnapshotAllocateNothing) {
  LatencyHistogram histogram(50 * kUs);
  const testing::AllocationGuard guard;
  for (std::int64_t i = 0; i < 100'000; ++i) histogram.Record((i * 7919) % (20 * kS));
  const LatencySummary s = histogram.Snapshot();
  EXPECT_EQ(guard.count(), 0u);
  EXPECT_EQ(s.count, 100'000u);
}

// One writer records while another thread takes snapshots: every snapshot is ordered and counts
// only grow; the final one has everything.
TEST(LatencyHistogram, SnapshotsWhileAnotherThreadRecords) {
  LatencyHistogram histogram(200 * kUs);
  constexpr std::int64_t kValues = 300'000;
  std::atomic<bool> done{false};
  std::thread writer([&] {
    for (std::int64_t i = 0; i < kValues; ++i) histogram.Record((i * 104729) % (3 * kMs));
    done.store(true, std::memory_order_release);
  });
  std::uint64_t last_count = 0, bad = 0, snapshots = 0;
  while (!done.load(std::memory_order_acquire)) {
    const LatencySummary s = histogram.Snapshot();
    ++snapshots;
    bad += s.count < last_count ? 1 : 0;
    last_count = s.count;
    if (s.count == 0) continue;
    bad += (s.min_ns <= s.p50_ns && s.p50_ns <= s.p90_ns && s.p90_ns <= s.p99_ns && s.p99_ns <= s.p999_ns &&
            s.p999_ns <= s.p9999_ns && s.p9999_ns <= s.max_ns)
               ? 0
               : 1;
  }
  writer.join();
  EXPECT_EQ(bad, 0u) << "of " << snapshots << " snapshots";
  RecordProperty("snapshots", std::to_string(snapshots));
  EXPECT_EQ(histogram.Snapshot().count, static_cast<std::uint64_t>(kValues));
}

}  // namespace
}  // namespace foresight::rt
