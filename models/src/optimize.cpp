#include "foresight/models/optimize.hpp"

#include <algorithm>
#include <cmath>
#include <numeric>

namespace foresight::models {

MinimizeResult NelderMead(const std::function<double(const std::vector<double>&)>& f, const std::vector<double>& x0,
                          const std::vector<double>& scale, const std::vector<double>& lower,
                          const std::vector<double>& upper, const MinimizeOptions& options) {
  const std::size_t n = x0.size();
  MinimizeResult result;
  auto clamp = [&](std::vector<double> x) {
    for (std::size_t i = 0; i < n; ++i) {
      if (!lower.empty()) x[i] = std::max(x[i], lower[i]);
      if (!upper.empty()) x[i] = std::min(x[i], upper[i]);
    }
    return x;
  };
  auto eval = [&](const std::vector<double>& x) {
    ++result.evaluations;
    return f(x);
  };
  // Initial simplex: x0 and one step along each axis.
  std::vector<std::vector<double>> pts{clamp(x0)};
  for (std::size_t i = 0; i < n; ++i) {
    std::vector<double> x = x0;
    x[i] += options.initial_step * scale[i];
    pts.push_back(clamp(x));
  }
  std::vector<double> vals;
  vals.reserve(pts.size());
  for (const auto& p : pts) vals.push_back(eval(p));
  std::vector<std::size_t> order(n + 1);
  while (result.evaluations < options.max_evaluations) {
    std::iota(order.begin(), order.end(), 0);
    std::sort(order.begin(), order.end(), [&](std::size_t a, std::size_t b) { return vals[a] < vals[b]; });
    const std::size_t best = order.front(), worst = order.back(), second = order[n - 1];
    if (std::abs(vals[worst] - vals[best]) < options.tolerance * (std::abs(vals[best]) + 1e-12)) break;
    std::vector<double> centroid(n, 0.0);
    for (std::size_t k = 0; k < n; ++k) {
      for (std::size_t i = 0; i < n; ++i) centroid[i] += pts[order[k]][i] / static_cast<double>(n);
    }
    auto along = [&](double t) {
      std::vector<double> x(n);
      for (std::size_t i = 0; i < n; ++i) x[i] = centroid[i] + t * (pts[worst][i] - centroid[i]);
      return clamp(x);
    };
    const std::vector<double> reflected = along(-1.0);
    const double fr = eval(reflected);
    if (fr < vals[best]) {
      const std::vector<double> expanded = along(-2.0);
      const double fe = eval(expanded);
      if (fe < fr)
        pts[worst] = expanded, vals[worst] = fe;
      else
        pts[worst] = reflected, vals[worst] = fr;
    } else if (fr < vals[second]) {
      pts[worst] = reflected, vals[worst] = fr;
    } else {
      const std::vector<double> contracted = along(fr < vals[worst] ? -0.5 : 0.5);
      const double fc = eval(contracted);
      if (fc < std::min(fr, vals[worst])) {
        pts[worst] = contracted, vals[worst] = fc;
      } else {
        // Shrink towards the best point.
        for (std::size_t k = 0; k <= n; ++k) {
          if (k == best) continue;
          for (std::size_t i = 0; i < n; ++i) pts[k][i] = pts[best][i] + 0.5 * (pts[k][i] - pts[best][i]);
          pts[k] = clamp(pts[k]);
          vals[k] = eval(pts[k]);
        }
      }
    }
  }
  const std::size_t best = static_cast<std::size_t>(std::min_element(vals.begin(), vals.end()) - vals.begin());
  result.x = pts[best];
  result.value = vals[best];
  return result;
}

}  // namespace foresight::models
