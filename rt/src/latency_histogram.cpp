#include "foresight/rt/latency_histogram.hpp"

#include <limits>
#include <stdexcept>
#include <string>

namespace foresight::rt {
namespace {

constexpr std::int64_t kNoMinimum = std::numeric_limits<std::int64_t>::max();

// The rank ceil(count·num/den) of a quantile num/den, at least 1, without overflowing.
std::uint64_t Rank(std::uint64_t count, std::uint64_t num, std::uint64_t den) {
  const std::uint64_t rank = count / den * num + (count % den * num + den - 1) / den;
  return rank == 0 ? 1 : rank;
}

}  // namespace

LatencyHistogram::LatencyHistogram(std::int64_t budget_ns) : budget_ns_(budget_ns), min_ns_(kNoMinimum) {
  if (budget_ns < 0) {
    throw std::invalid_argument("LatencyHistogram: budget_ns is " + std::to_string(budget_ns) +
                                ", expected >= 0 (0: no budget)");
  }
}

std::int64_t LatencyHistogram::BucketLowerNs(std::size_t index) {
  if (index < kLinearBuckets) return static_cast<std::int64_t>(index) * 1000;
  if (index >= kOverflowBucket) return kOverflowNs;
  // Octave k, sub-bucket s: 15625 ns · 2^k · (64 + s), exact in integers.
  const std::size_t i = index - kLinearBuckets;
  const int k = static_cast<int>(i / kSubBuckets);
  const auto s = static_cast<std::int64_t>(i % kSubBuckets);
  return (kSubBucketUnitNs << k) * (kSubBuckets + s);
}

std::int64_t LatencyHistogram::BucketUpperNs(std::size_t index) {
  if (index >= kOverflowBucket) return std::numeric_limits<std::int64_t>::max();
  if (index + 1 == kOverflowBucket) return kOverflowNs;  // the last log bucket is cut at 10 s
  return BucketLowerNs(index + 1);
}

void LatencyHistogram::Merge(const LatencyHistogram& other) {
  if (other.budget_ns_ != budget_ns_) {
    throw std::invalid_argument("LatencyHistogram::Merge: budgets differ (" + std::to_string(budget_ns_) + " ns and " +
                                std::to_string(other.budget_ns_) + " ns)");
  }
  // Sums of counts; extremes and the longest run by comparison.
  for (std::size_t i = 0; i < kBuckets; ++i) Bump(counts_[i], other.bucket_count(i));
  Bump(sum_ns_, other.sum_ns_.load(std::memory_order_relaxed));
  Bump(misses_, other.misses_.load(std::memory_order_relaxed));
  const std::int64_t other_min = other.min_ns_.load(std::memory_order_relaxed);
  const std::int64_t other_max = other.max_ns_.load(std::memory_order_relaxed);
  if (other_min < min_ns_.load(std::memory_order_relaxed)) min_ns_.store(other_min, std::memory_order_relaxed);
  if (other_max > max_ns_.load(std::memory_order_relaxed)) max_ns_.store(other_max, std::memory_order_relaxed);
  const std::uint64_t other_run = other.longest_miss_run_.load(std::memory_order_relaxed);
  if (other_run > longest_miss_run_.load(std::memory_order_relaxed)) {
    longest_miss_run_.store(other_run, std::memory_order_relaxed);
  }
}

LatencySummary LatencyHistogram::Snapshot() const {
  // The bucket counts once; count is their sum, so the ranks below always fall in a bucket.
  std::array<std::uint64_t, kBuckets> counts;
  LatencySummary s;
  s.budget_ns = budget_ns_;
  for (std::size_t i = 0; i < kBuckets; ++i) {
    counts[i] = bucket_count(i);
    s.count += counts[i];
  }
  if (s.count == 0) return s;

  // Exact fields. A record seen in a bucket but not yet in max_ns (or min_ns) widens them to
  // that bucket's edge, so that min <= every percentile <= max holds in every snapshot.
  s.max_ns = max_ns_.load(std::memory_order_relaxed);
  s.min_ns = min_ns_.load(std::memory_order_relaxed);
  std::size_t first = 0, last = kBuckets - 1;
  while (counts[first] == 0) ++first;
  while (counts[last] == 0) --last;
  if (s.min_ns == kNoMinimum || s.min_ns > BucketUpperNs(first) - 1) s.min_ns = BucketLowerNs(first);
  if (s.max_ns < BucketLowerNs(last)) s.max_ns = last == kOverflowBucket ? kOverflowNs : BucketUpperNs(last) - 1;
  s.mean_ns = static_cast<std::int64_t>(sum_ns_.load(std::memory_order_relaxed) / s.count);
  s.misses = misses_.load(std::memory_order_relaxed);
  s.longest_miss_run = longest_miss_run_.load(std::memory_order_relaxed);

  // One pass over the cumulative counts for the five ranks, in increasing order.
  struct Quantile {
    std::uint64_t num, den;
    std::int64_t* out;
  };
  const std::array<Quantile, 5> quantiles{{{1, 2, &s.p50_ns},
                                           {9, 10, &s.p90_ns},
                                           {99, 100, &s.p99_ns},
                                           {999, 1000, &s.p999_ns},
                                           {9999, 10000, &s.p9999_ns}}};
  std::size_t q = 0;
  std::uint64_t cumulative = 0;
  for (std::size_t i = first; i <= last && q < quantiles.size(); ++i) {
    cumulative += counts[i];
    while (q < quantiles.size() && cumulative >= Rank(s.count, quantiles[q].num, quantiles[q].den)) {
      const std::int64_t upper = i == kOverflowBucket ? s.max_ns : BucketUpperNs(i);
      *quantiles[q].out = upper < s.max_ns ? upper : s.max_ns;
      ++q;
    }
  }
  return s;
}

std::vector<LatencyBucket> LatencyHistogram::NonEmptyBuckets() const {
  std::vector<LatencyBucket> buckets;
  const std::int64_t max_ns = max_ns_.load(std::memory_order_relaxed);
  for (std::size_t i = 0; i < kBuckets; ++i) {
    const std::uint64_t c = bucket_count(i);
    if (c == 0) continue;
    const std::int64_t upper = i == kOverflowBucket ? (max_ns > kOverflowNs ? max_ns : kOverflowNs) : BucketUpperNs(i);
    buckets.push_back({BucketLowerNs(i), upper, c});
  }
  return buckets;
}

}  // namespace foresight::rt
