// Matching detected objects to ground truth by footprint overlap, for the perception figures.
#pragma once

#include "foresight/models/geometry.hpp"

#include <vector>

namespace foresight::bench {

// Intersection over union of two world footprints, sampled on a 1 mm lattice over their joint
// bounding box (0 when their boxes do not overlap).
double FootprintIou(const models::Footprint& a_W, const models::Footprint& b_W);

// The share of a's area that `by` covers, sampled on a 1 mm lattice over a's bounding box.
double CoveredFraction(const models::Footprint& a_W, const models::Footprint& by_W);

// One-to-one matching: pairs with IoU >= min_iou are taken in decreasing IoU (ties: lower
// estimate index, then lower truth index), each estimate and each truth at most once.
struct IouMatching {
  std::vector<int> truth_of_estimate;  // -1: a false positive
  std::vector<int> estimate_of_truth;  // -1: missed
  int matched = 0;
};
IouMatching MatchByIou(const std::vector<models::Footprint>& estimates_W,
                       const std::vector<models::Footprint>& truths_W, double min_iou = 0.5);

}  // namespace foresight::bench
