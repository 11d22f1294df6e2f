#include "foresight/perception/foreground.hpp"

#include <cmath>

#include "config_check.hpp"

namespace foresight::perception {

ForegroundStage::ForegroundStage(const models::HeightmapGrid& grid, const ForegroundConfig& config)
    : grid_(grid), config_(config) {
  internal::RequireConfig(config.min_height_m > 0.0 && std::isfinite(config.min_height_m), "foreground.min_height_m",
                          config.min_height_m, "a finite value > 0");
}

ForegroundMask ForegroundStage::AllocateOutput() const {
  ForegroundMask m;
  m.mask.create(grid_.rows, grid_.cols, CV_8UC1);
  return m;
}

void ForegroundStage::Calc(const Heightmap& heightmap, ForegroundMask* out) const {
  // NaN (unobserved) compares false, so it is background.
  const std::size_t cells = heightmap.height_m.total();
  const float* top = heightmap.height_m.ptr<float>();
  std::uint8_t* mask = out->mask.ptr<std::uint8_t>();
  const auto threshold = static_cast<float>(config_.min_height_m);
  int n = 0;
  for (std::size_t k = 0; k < cells; ++k) {
    const bool fg = top[k] >= threshold;
    mask[k] = fg ? 255 : 0;
    n += fg ? 1 : 0;
  }
  out->cells = n;
}

}  // namespace foresight::perception
