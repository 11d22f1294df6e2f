// `foresight bench rt`: the control cycle's wake-up latency against cyclictest's, in the same run
// under the same load. The controller's ControlCycle runs on its CycleThread on the wall clock,
// against the drive emulators on a virtual CAN bus, moving the arm along slow straight lines; an
// MCTS planner plans again and again on a published scene on normal-priority threads; stress-ng
// loads the machine. Blocks of our cycle and of cyclictest (same period, priority, CPU, memory
// locking, number of wake-ups) alternate in ABBA order, so that drift of a shared machine hits
// both alike; the two blocks of a pair wake at the same phase to the clock (with a period that is
// a multiple of the kernel's tick, a wake-up on the tick is slower, and so is a cycle the tick
// interrupts), the pairs' phases spread evenly over the period. The planner and stress-ng run
// through both kinds of block.
//
// Both latencies are "woke - scheduled" right after an absolute clock_nanosleep on
// CLOCK_MONOTONIC, in whole microseconds truncated as cyclictest truncates them, with everything
// from kHistogramUs up counted as kHistogramUs on both sides (cyclictest's histogram overflow).
#pragma once

#include "foresight/drivers/device_config.hpp"
#include "foresight/models/push_params.hpp"

#include <Eigen/Core>
#include <nlohmann/json.hpp>

#include <cstdint>
#include <filesystem>
#include <span>
#include <string>
#include <string_view>
#include <vector>

namespace foresight::bench {

inline constexpr int kHistogramUs = 10000;  // cyclictest -h: bins of 1 us up to 10 ms

struct RtBenchOptions {
  drivers::DeviceConfig devices;              // the bus (its cycle rate is the period), the drives
  Eigen::Vector3d home_B_m{0.45, 0.0, 0.30};  // tool point at power-up
  int fifo_priority = 80;                     // both sides; SCHED_FIFO where granted
  int cpu = -1;                               // both pinned here; -1: the last online CPU
  bool lock_memory = true;                    // mlockall here, cyclictest -m
  int seconds = 300;                          // measured, both kinds of block together
  int block_seconds = 3;                      // one block of either kind
  std::filesystem::path scene;                // the planner's scene file
  double budget_ms = 200.0;                   // per decision
  int planner_threads = 2;
  double grasp_threshold = 0.8;
  models::PushParams params;  // the planner's push model
  int bootstrap_resamples = 2000;
  std::uint64_t seed = 1;                 // the pairs' phases and the bootstrap
  std::string cyclictest = "cyclictest";  // programs, looked up on PATH
  std::string stress_ng = "stress-ng";
};

// Runs the benchmark (about 1.2 x seconds) and returns its report: policy ("SCHED_FIFO" or
// "SCHED_OTHER"), samples, cyclictest_samples, blocks (per kind), seconds, period_us,
// wakeup_us_p99/_p999, cyclictest_us_p99/_p999, ratio_p999 and ratio_p999_ci95 ([lo, hi]),
// cycle_compute_us_p99 (Read..Write), overruns, decision_ms_p99, perception_ms_p99 and
// end_to_end_ms_p99 (null: not measured here), and more. Call it from the main thread: the child
// processes are killed when the thread that started them ends. Throws std::runtime_error naming
// the package when cyclictest or stress-ng is missing (checked first), when a child fails, or
// when the emulated drives do not come up; std::invalid_argument for bad options.
nlohmann::json RunRtBench(const RtBenchOptions& options);

// What cyclictest's --histfile holds for one thread (-t1): counts[us] samples in [us, us + 1) us,
// and the overflows, samples from counts.size() us up.
struct CyclictestHistogram {
  std::vector<std::int64_t> counts;
  std::int64_t overflows = 0;
};
// Parses it; throws std::runtime_error naming `source`, the line and what was expected (two
// columns, consecutive bins from 0, a "# Total:" that matches the counts).
CyclictestHistogram ParseCyclictestHistogram(std::string_view text, std::string_view source);
// One sample per count, each overflow as counts.size() us.
std::vector<std::int32_t> HistogramSamples(const CyclictestHistogram& histogram);

// Nearest rank: the smallest sample v with at least q % of the samples at or below it (q in
// (0, 100]). Reorders `samples`. Throws std::invalid_argument for no samples or q out of range.
std::int32_t NearestRankPercentile(std::span<std::int32_t> samples, double q);

// The phase (us, 0 to period_us - 1) of each of `pairs` block pairs: one in each of `pairs` equal
// slices of the period, each drawn uniformly within its slice, the slices in a seeded random
// order; so that even a short run samples the phase to the tick evenly. Throws
// std::invalid_argument for no pairs or no period.
std::vector<int> BlockPhasesUs(std::size_t pairs, int period_us, std::uint64_t seed);

// ours[k] and theirs[k]: the samples (us) of the k-th block of each side, run back to back.
// ratio: the q-th percentile over all of ours / the same over all of theirs; lo, hi: the 95 %
// percentile interval of that ratio over `resamples` paired block resamples (n pairs drawn with
// replacement, seeded). Throws std::invalid_argument for no pairs, unequal counts or an empty
// block; the ratio is NaN where theirs is 0.
struct RatioInterval {
  double ratio = 0.0, lo = 0.0, hi = 0.0;
};
RatioInterval PairedBlockBootstrap(const std::vector<std::vector<std::int32_t>>& ours,
                                   const std::vector<std::vector<std::int32_t>>& theirs, double q, int resamples,
                                   std::uint64_t seed);

}  // namespace foresight::bench
