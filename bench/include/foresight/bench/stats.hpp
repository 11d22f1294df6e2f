// Statistics for benchmark reports: order statistics, means with standard errors, binomial
// intervals, rank correlation. Pure functions of their samples.
#pragma once

#include <array>
#include <vector>

namespace foresight::bench {

// Linear-interpolated percentile (q in [0, 100]) of a sample; NaN for an empty sample.
double Percentile(std::vector<double> values, double q);
inline double Median(const std::vector<double>& values) { return Percentile(values, 50.0); }
double Mean(const std::vector<double>& values);  // NaN for an empty sample

// Standard error of the mean, s / sqrt(n) with the n - 1 sample deviation; NaN for n < 2.
double StandardError(const std::vector<double>& values);

// Ratio of sums sum(a) / sum(b) over paired samples, with its delta-method standard error
// sqrt(sum((a_i - r b_i)^2) / (n (n - 1))) / mean(b). NaN ratio when sum(b) = 0, NaN error for
// n < 2. (VFT's actions figure is such a ratio: all episodes' actions over successes.)
struct Ratio {
  double value;
  double se;
};
Ratio RatioOfSums(const std::vector<double>& a, const std::vector<double>& b);

// Wilson score interval at 95% for `successes` of `n` trials; {0, 1} for n = 0.
std::array<double, 2> WilsonInterval95(int successes, int n);

// Spearman rank correlation with average ranks for ties; NaN when either sample is constant or
// the samples differ in size or hold fewer than 2 values.
double Spearman(const std::vector<double>& x, const std::vector<double>& y);

}  // namespace foresight::bench
