// Derivative-free minimisation for fitting model parameters to data (Nelder-Mead simplex).
#pragma once

#include <functional>
#include <vector>

namespace foresight::models {

struct MinimizeOptions {
  int max_evaluations = 400;
  double initial_step = 0.1;  // relative to each parameter's scale
  double tolerance = 1e-4;    // stop when the simplex's values differ by less than this
};

struct MinimizeResult {
  std::vector<double> x;
  double value = 0.0;
  int evaluations = 0;
};

// Minimises f over x, starting at x0; scale[i] (> 0) is parameter i's typical magnitude, and
// lower/upper (same size, may be empty) clamp every trial point.
MinimizeResult NelderMead(const std::function<double(const std::vector<double>&)>& f, const std::vector<double>& x0,
                          const std::vector<double>& scale, const std::vector<double>& lower,
                          const std::vector<double>& upper, const MinimizeOptions& options = {});

}  // namespace foresight::models
