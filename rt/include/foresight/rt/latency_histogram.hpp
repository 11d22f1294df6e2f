// A fixed-memory histogram of durations (HdrHistogram's log-linear idea) for the controller's
// latency recorder. Buckets: 1 µs wide from 0 to 1 ms; above 1 ms each power-of-two range
// [1 ms·2^k, 1 ms·2^(k+1)) is split into 64 equal sub-buckets (width ≤ 1/64 ≈ 1.6% of the value),
// the last one cut at 10 s; one overflow bucket from 10 s up. Minimum, maximum, sum and the budget
// misses are kept exactly. All storage is inline: nothing is allocated after construction.
//
// Threads: one writer at a time calls Record (wait-free: relaxed loads and stores, no lock,
// allocation, log or throw). Any other thread may call Snapshot and the bucket accessors while it
// records; each counter is read atomically, so a snapshot taken during recording may be a few
// records apart between fields (the percentiles are always consistent with `count`).
#pragma once

#include <algorithm>
#include <array>
#include <atomic>
#include <bit>
#include <cstddef>
#include <cstdint>
#include <vector>

namespace foresight::rt {

// What a histogram says, in nanoseconds. A percentile is the upper edge of the bucket that holds
// the rank ceil(q·count), cut to max_ns (in the overflow bucket: max_ns): never below the true
// percentile, above it by at most that bucket's width. All zero when count is 0.
struct LatencySummary {
  std::uint64_t count = 0;
  std::int64_t p50_ns = 0, p90_ns = 0, p99_ns = 0, p999_ns = 0, p9999_ns = 0;
  std::int64_t max_ns = 0, min_ns = 0, mean_ns = 0;  // exact (mean rounded down)
  std::int64_t budget_ns = 0;                        // 0: none
  std::uint64_t misses = 0;                          // values > budget_ns
  std::uint64_t longest_miss_run = 0;                // most consecutive misses
  bool operator==(const LatencySummary&) const = default;
};

// One bucket: values in [lower_ns, upper_ns); the overflow bucket is [10 s, max_ns].
struct LatencyBucket {
  std::int64_t lower_ns = 0, upper_ns = 0;
  std::uint64_t count = 0;
  bool operator==(const LatencyBucket&) const = default;
};

class LatencyHistogram {
 public:
  static constexpr std::int64_t kLinearLimitNs = 1'000'000;    // 1 µs buckets below this
  static constexpr std::int64_t kOverflowNs = 10'000'000'000;  // the overflow bucket from here
  static constexpr int kSubBuckets = 64;                       // per power-of-two range above 1 ms
  static constexpr std::size_t kLinearBuckets = 1000;
  static constexpr std::size_t kLogBuckets = 13 * kSubBuckets + 15;  // 1 ms .. 8.192 s, then to 10 s
  static constexpr std::size_t kBuckets = kLinearBuckets + kLogBuckets + 1;
  static constexpr std::size_t kOverflowBucket = kBuckets - 1;

  // budget_ns > 0: Record counts values above it as misses; 0: no budget. Throws
  // std::invalid_argument for a negative budget.
  explicit LatencyHistogram(std::int64_t budget_ns = 0);
  LatencyHistogram(const LatencyHistogram&) = delete;
  LatencyHistogram& operator=(const LatencyHistogram&) = delete;

  // Writer thread, wait-free, real-time safe. Negative durations count as 0.
  void Record(std::int64_t duration_ns) {
    // The bucket, the sum and the exact extremes.
    const std::int64_t v = duration_ns < 0 ? 0 : duration_ns;
    Bump(counts_[BucketIndex(v)], 1);
    Bump(sum_ns_, static_cast<std::uint64_t>(v));
    if (v < min_ns_.load(std::memory_order_relaxed)) min_ns_.store(v, std::memory_order_relaxed);
    if (v > max_ns_.load(std::memory_order_relaxed)) max_ns_.store(v, std::memory_order_relaxed);
    // Budget misses and the current run of them.
    if (budget_ns_ == 0) return;
    if (v <= budget_ns_) {
      miss_run_ = 0;
      return;
    }
    Bump(misses_, 1);
    if (++miss_run_ > longest_miss_run_.load(std::memory_order_relaxed)) {
      longest_miss_run_.store(miss_run_, std::memory_order_relaxed);
    }
  }

  // Adds `other`'s counts into this one (combining threads). Called by this histogram's writer,
  // or while it has none; `other` may be recording. The longest miss run becomes the longer of
  // the two (runs on different threads do not join). Not real-time safe: throws
  // std::invalid_argument when the budgets differ.
  void Merge(const LatencyHistogram& other);

  // Any thread, allocation-free.
  LatencySummary Snapshot() const;
  std::int64_t budget_ns() const { return budget_ns_; }
  std::uint64_t bucket_count(std::size_t index) const { return counts_[index].load(std::memory_order_relaxed); }
  // The non-empty buckets in increasing order (allocates: not on the real-time path).
  std::vector<LatencyBucket> NonEmptyBuckets() const;

  // Bucket geometry: the bucket of a value >= 0, and its edges [lower, upper) (the overflow
  // bucket's upper edge is INT64_MAX).
  static std::size_t BucketIndex(std::int64_t value_ns) {
    if (value_ns < kLinearLimitNs) return static_cast<std::size_t>(value_ns / 1000);
    if (value_ns >= kOverflowNs) return kOverflowBucket;
    // value = 15625·q with q in [64, 640000): octave k = floor(log2 q) - 6, sub-bucket (q >> k) - 64.
    const auto q = static_cast<std::uint64_t>(value_ns / kSubBucketUnitNs);
    const int k = std::max(0, static_cast<int>(std::bit_width(q)) - 7);  // q >= 64 here: k >= 0
    return kLinearBuckets + static_cast<std::size_t>(k * kSubBuckets) +
           static_cast<std::size_t>((q >> k) - kSubBuckets);
  }
  static std::int64_t BucketLowerNs(std::size_t index);
  static std::int64_t BucketUpperNs(std::size_t index);

 private:
  static constexpr std::int64_t kSubBucketUnitNs = kLinearLimitNs / kSubBuckets;  // 15625 ns
  // Single-writer increment: a load and a store, no locked read-modify-write.
  static void Bump(std::atomic<std::uint64_t>& c, std::uint64_t n) {
    c.store(c.load(std::memory_order_relaxed) + n, std::memory_order_relaxed);
  }

  std::int64_t budget_ns_;
  std::uint64_t miss_run_ = 0;  // writer only
  std::atomic<std::uint64_t> sum_ns_{0}, misses_{0}, longest_miss_run_{0};
  std::atomic<std::int64_t> min_ns_, max_ns_{0};
  std::array<std::atomic<std::uint64_t>, kBuckets> counts_{};
};

}  // namespace foresight::rt
