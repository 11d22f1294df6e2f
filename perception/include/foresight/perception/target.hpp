// Stage 6: which instance is the target, by colour.
//
// Input: Segmentation and Heightmap. Output: each instance's target score (the fraction of its
// visible cells, those labelled with it, whose colour is in the HSV range) and a TargetResult. Exactly one instance
// scoring at least min_fraction is the target; none is kNotFound; more than one is kAmbiguous (no guess: a wrong target
// is worse than none). Run time: no allocation, no throw.
#pragma once

#include <cstdint>
#include <span>

#include "foresight/perception/heightmap.hpp"
#include "foresight/perception/segmentation.hpp"

namespace foresight::perception {

// A colour range in HSV: hue in degrees [0, 360) (hue_min > hue_max wraps through red),
// saturation and value in [0, 1]. The default holds the published target, RGB (78, 121, 167):
// hue 211 deg, saturation 0.53, value 0.65, under any shading.
struct HsvRange {
  double hue_min_deg = 195.0;
  double hue_max_deg = 228.0;
  double saturation_min = 0.3;
  double saturation_max = 1.0;
  double value_min = 0.15;
  double value_max = 1.0;

  bool Contains(std::uint8_t r, std::uint8_t g, std::uint8_t b) const;
};

struct TargetConfig {
  HsvRange colour{};
  double min_fraction = 0.5;  // of an instance's cells in the range, for it to be the target
};

enum class TargetStatus : std::uint8_t { kFound, kNotFound, kAmbiguous };

struct TargetResult {
  TargetStatus status = TargetStatus::kNotFound;
  int instance = -1;   // the target's instance when kFound
  int candidates = 0;  // instances at or above min_fraction
  double score = 0.0;  // the target's fraction (kFound), else the best fraction seen
};

class TargetStage {
 public:
  // Throws std::invalid_argument naming the field when the range or fraction is unusable.
  explicit TargetStage(const TargetConfig& config);

  // `scores` must hold segmentation.num_instances entries. With an empty colour map (no rgb)
  // every score is 0 and the result is kNotFound.
  void Calc(const Segmentation& segmentation, const Heightmap& heightmap, std::span<double> scores,
            TargetResult* out) const;

 private:
  TargetConfig config_;
};

}  // namespace foresight::perception
