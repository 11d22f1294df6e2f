#include "foresight/bench/stats.hpp"

#include <gtest/gtest.h>

#include <cmath>

namespace foresight::bench {
namespace {

TEST(Percentile, InterpolatesLinearlyAndHandlesEmptySamples) {
  EXPECT_DOUBLE_EQ(Percentile({4, 1, 3, 2}, 50), 2.5);
  EXPECT_DOUBLE_EQ(Percentile({4, 1, 3, 2}, 100), 4.0);
  EXPECT_DOUBLE_EQ(Percentile({4, 1, 3, 2}, 0), 1.0);
  EXPECT_TRUE(std::isnan(Percentile({}, 50)));
}

TEST(StandardError, IsTheSampleDeviationOverRootN) {
  // Deviations -1.5 -0.5 0.5 1.5: s^2 = 5 / 3, SE = sqrt(5 / 12).
  EXPECT_NEAR(StandardError({1, 2, 3, 4}), std::sqrt(5.0 / 12.0), 1e-15);
  EXPECT_TRUE(std::isnan(StandardError({1})));
}

TEST(RatioOfSums, ValueAndDeltaMethodError) {
  // Actions 2, 3, 15 of episodes that succeeded, succeeded, failed: 20 actions / 2 successes.
  const Ratio r = RatioOfSums({2, 3, 15}, {1, 1, 0});
  EXPECT_DOUBLE_EQ(r.value, 10.0);
  // Residuals a - r b: -8, -7, 15; sum of squares 338; SE = sqrt(338 / 6) / (2 / 3).
  EXPECT_NEAR(r.se, std::sqrt(338.0 / 6.0) * 1.5, 1e-12);
  EXPECT_TRUE(std::isnan(RatioOfSums({1, 2}, {0, 0}).value));
  // Every episode succeeding: the ratio is the plain mean and its error the mean's.
  const Ratio all = RatioOfSums({2, 3, 4}, {1, 1, 1});
  EXPECT_DOUBLE_EQ(all.value, 3.0);
  EXPECT_NEAR(all.se, StandardError({2, 3, 4}), 1e-15);
}

TEST(WilsonInterval95, KnownValues) {
  const auto all = WilsonInterval95(660, 660);
  EXPECT_NEAR(all[0], 0.99421, 1e-4);
  EXPECT_DOUBLE_EQ(all[1], 1.0);
  const auto half = WilsonInterval95(5, 10);
  EXPECT_NEAR(half[0], 0.2366, 1e-4);
  EXPECT_NEAR(half[1], 0.7634, 1e-4);
  const auto none = WilsonInterval95(0, 0);
  EXPECT_EQ(none[0], 0.0);
  EXPECT_EQ(none[1], 1.0);
}

TEST(Spearman, AverageRanksForTies) {
  EXPECT_DOUBLE_EQ(Spearman({1, 2, 3, 4}, {10, 20, 30, 40}), 1.0);
  EXPECT_DOUBLE_EQ(Spearman({1, 2, 3, 4}, {4, 3, 2, 1}), -1.0);
  // x ranks 0 1 2 3, y = {1, 1, 2, 3} ranks 0.5 0.5 2 3: r = 4.5 / sqrt(5 * 4.5).
  EXPECT_NEAR(Spearman({1, 2, 3, 4}, {1, 1, 2, 3}), 4.5 / std::sqrt(5.0 * 4.5), 1e-12);
  EXPECT_TRUE(std::isnan(Spearman({1, 1, 1}, {1, 2, 3})));
  EXPECT_TRUE(std::isnan(Spearman({1, 2}, {1, 2, 3})));
}

}  // namespace
}  // namespace foresight::bench
