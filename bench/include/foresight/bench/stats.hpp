// Order statistics for benchmark reports.
#pragma once

#include <vector>

namespace foresight::bench {

// Linear-interpolated percentile (q in [0, 100]) of a sample; NaN for an empty sample.
double Percentile(std::vector<double> values, double q);
inline double Median(const std::vector<double>& values) { return Percentile(values, 50.0); }
double Mean(const std::vector<double>& values);  // NaN for an empty sample

}  // namespace foresight::bench
