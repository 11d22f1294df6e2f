// Stage 3: heightmap -> foreground mask (cells standing above the table).
//
// Input: Heightmap. Output: ForegroundMask, 255 where the cell's top is at least min_height_m
// above the table, 0 elsewhere (unobserved cells are background).
#pragma once

#include <opencv2/core.hpp>

#include "foresight/perception/heightmap.hpp"

namespace foresight::perception {

struct ForegroundConfig {
  double min_height_m = 0.01;  // above depth noise (about 1.6 mm at 0.8 m), below any object
};

struct ForegroundMask {
  cv::Mat mask;  // CV_8UC1 rows x cols, 255 = foreground
  int cells = 0;
};

class ForegroundStage {
 public:
  // Throws std::invalid_argument naming the field when the configuration is unusable.
  ForegroundStage(const models::HeightmapGrid& grid, const ForegroundConfig& config);

  ForegroundMask AllocateOutput() const;                             // configure time
  void Calc(const Heightmap& heightmap, ForegroundMask* out) const;  // run time: no allocation, no throw

 private:
  models::HeightmapGrid grid_;
  ForegroundConfig config_;
};

}  // namespace foresight::perception
