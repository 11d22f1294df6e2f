#include "foresight/bench/matching.hpp"

#include <algorithm>
#include <tuple>

namespace foresight::bench {
namespace {

using models::Vec2;

struct Box {
  Vec2 lo, hi;
};
Box Bounds(const models::Footprint& f) {
  Box b{Vec2::Constant(1e9), Vec2::Constant(-1e9)};
  for (const models::ConvexPolygon& p : f.parts()) {
    for (const Vec2& v : p.vertices()) b.lo = b.lo.cwiseMin(v), b.hi = b.hi.cwiseMax(v);
  }
  return b;
}

}  // namespace

double CoveredFraction(const models::Footprint& a, const models::Footprint& by) {
  const Box ba = Bounds(a);
  constexpr double kStep = 0.001;
  const int nx = models::CellCentresWithin(ba.hi.x() - ba.lo.x(), kStep);
  const int ny = models::CellCentresWithin(ba.hi.y() - ba.lo.y(), kStep);
  int inside = 0, covered = 0;
  for (int ix = 0; ix < nx; ++ix) {
    for (int iy = 0; iy < ny; ++iy) {
      const Vec2 q = ba.lo + kStep * Vec2(ix + 0.5, iy + 0.5);
      if (!a.Contains(q)) continue;
      ++inside;
      covered += by.Contains(q) ? 1 : 0;
    }
  }
  return inside > 0 ? static_cast<double>(covered) / inside : 0.0;
}

double FootprintIou(const models::Footprint& a, const models::Footprint& b) {
  const Box ba = Bounds(a), bb = Bounds(b);
  const Vec2 lo = ba.lo.cwiseMax(bb.lo), hi = ba.hi.cwiseMin(bb.hi);
  if (lo.x() >= hi.x() || lo.y() >= hi.y()) return 0.0;
  const Vec2 ulo = ba.lo.cwiseMin(bb.lo), uhi = ba.hi.cwiseMax(bb.hi);
  constexpr double kStep = 0.001;
  int in_a = 0, in_b = 0, both = 0;
  const int nx = models::CellCentresWithin(uhi.x() - ulo.x(), kStep);
  const int ny = models::CellCentresWithin(uhi.y() - ulo.y(), kStep);
  for (int ix = 0; ix < nx; ++ix) {
    for (int iy = 0; iy < ny; ++iy) {
      const Vec2 q = ulo + kStep * Vec2(ix + 0.5, iy + 0.5);
      const bool ia = a.Contains(q), ib = b.Contains(q);
      in_a += ia, in_b += ib, both += ia && ib;
    }
  }
  const int uni = in_a + in_b - both;
  return uni > 0 ? static_cast<double>(both) / uni : 0.0;
}

IouMatching MatchByIou(const std::vector<models::Footprint>& estimates_W,
                       const std::vector<models::Footprint>& truths_W, double min_iou) {
  const int n_est = static_cast<int>(estimates_W.size()), n_gt = static_cast<int>(truths_W.size());
  std::vector<std::tuple<double, int, int>> pairs;  // (-IoU, estimate, truth): sorts best first
  for (int i = 0; i < n_est; ++i) {
    for (int j = 0; j < n_gt; ++j) {
      const double iou = FootprintIou(estimates_W[static_cast<std::size_t>(i)], truths_W[static_cast<std::size_t>(j)]);
      if (iou >= min_iou) pairs.emplace_back(-iou, i, j);
    }
  }
  std::sort(pairs.begin(), pairs.end());
  IouMatching m;
  m.truth_of_estimate.assign(static_cast<std::size_t>(n_est), -1);
  m.estimate_of_truth.assign(static_cast<std::size_t>(n_gt), -1);
  for (const auto& [neg_iou, i, j] : pairs) {
    int& t = m.truth_of_estimate[static_cast<std::size_t>(i)];
    int& e = m.estimate_of_truth[static_cast<std::size_t>(j)];
    if (t >= 0 || e >= 0) continue;
    t = j, e = i;
    ++m.matched;
  }
  return m;
}

}  // namespace foresight::bench
