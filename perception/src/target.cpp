#include "foresight/perception/target.hpp"

#include <algorithm>
#include <cmath>

#include "config_check.hpp"

namespace foresight::perception {

bool HsvRange::Contains(std::uint8_t r, std::uint8_t g, std::uint8_t b) const {
  const int hi = std::max({r, g, b}), lo = std::min({r, g, b});
  const double value = hi / 255.0;
  const double saturation = hi > 0 ? static_cast<double>(hi - lo) / hi : 0.0;
  if (value < value_min || value > value_max || saturation < saturation_min || saturation > saturation_max)
    return false;
  if (hi == lo) return false;  // grey: no hue
  double hue = 0.0;
  const double span = hi - lo;
  if (hi == r) {
    hue = 60.0 * ((g - b) / span);
  } else if (hi == g) {
    hue = 60.0 * ((b - r) / span) + 120.0;
  } else {
    hue = 60.0 * ((r - g) / span) + 240.0;
  }
  if (hue < 0.0) hue += 360.0;
  return hue_min_deg <= hue_max_deg ? hue >= hue_min_deg && hue <= hue_max_deg
                                    : hue >= hue_min_deg || hue <= hue_max_deg;
}

TargetStage::TargetStage(const TargetConfig& config) : config_(config) {
  const HsvRange& c = config.colour;
  const auto require = internal::RequireConfig;
  require(c.hue_min_deg >= 0.0 && c.hue_min_deg < 360.0, "target.colour.hue_min_deg", c.hue_min_deg, "in [0, 360)");
  require(c.hue_max_deg >= 0.0 && c.hue_max_deg < 360.0, "target.colour.hue_max_deg", c.hue_max_deg, "in [0, 360)");
  require(c.saturation_min >= 0.0 && c.saturation_min <= c.saturation_max && c.saturation_max <= 1.0,
          "target.colour.saturation_min", c.saturation_min, "in [0, saturation_max], saturation_max <= 1");
  require(c.value_min >= 0.0 && c.value_min <= c.value_max && c.value_max <= 1.0, "target.colour.value_min",
          c.value_min, "in [0, value_max], value_max <= 1");
  require(config.min_fraction > 0.0 && config.min_fraction <= 1.0, "target.min_fraction", config.min_fraction,
          "in (0, 1]");
}

void TargetStage::Calc(const Segmentation& seg, const Heightmap& hm, std::span<double> scores,
                       TargetResult* out) const {
  *out = TargetResult{};
  const std::uint8_t* rgb = hm.rgb.ptr<std::uint8_t>();
  const std::int32_t* label = seg.labels.ptr<std::int32_t>();
  for (int i = 0; i < seg.num_instances; ++i) {
    // Over the visible cells only (an instance completed under an occluder lists hidden ones).
    int in_range = 0, visible = 0;
    for (std::int32_t k : seg.InstanceCells(i)) {
      if (label[k] != i) continue;
      const std::uint8_t* c = rgb + 3 * k;
      ++visible;
      in_range += config_.colour.Contains(c[0], c[1], c[2]) ? 1 : 0;
    }
    const double score = visible == 0 ? 0.0 : static_cast<double>(in_range) / visible;
    scores[static_cast<std::size_t>(i)] = score;
    if (score >= config_.min_fraction) {
      ++out->candidates;
      if (out->candidates == 1) out->instance = i;
    }
    if (out->candidates == 0) out->score = std::max(out->score, score);
  }
  if (out->candidates == 1) {
    out->status = TargetStatus::kFound;
    out->score = scores[static_cast<std::size_t>(out->instance)];
  } else {
    out->status = out->candidates == 0 ? TargetStatus::kNotFound : TargetStatus::kAmbiguous;
    out->instance = -1;
  }
}

}  // namespace foresight::perception
