// Stage 2: point cloud -> top-down heightmap and colour map over the workspace grid.
//
// Input: PointCloud (world frame) and the frame's colour image (may be empty). Output: per grid
// cell (docs/published-setup.md oracle heightmap: x = x_min + res * row, y = y_min + res * col; the
// cell is the square centred there) the highest and lowest point above the table, the colour of
// the highest and the brightness of the darkest. Cells that no point reached are filled from their neighbours when most
// neighbours were observed (D435 holes inside a surface), else left unobserved (NaN).
#pragma once

#include <Eigen/Core>
#include <cstdint>
#include <opencv2/core.hpp>
#include <vector>

#include "foresight/models/workspace.hpp"
#include "foresight/perception/point_cloud.hpp"

namespace foresight::perception {

struct HeightmapConfig {
  // An unobserved cell is filled (median height, colour of the highest) when at least this many
  // of its 8 neighbours were observed, in [1, 8].
  int fill_min_neighbours = 5;
};

struct Heightmap {
  cv::Mat height_m;  // CV_32FC1 rows x cols: highest point above the table (m), NaN = unobserved
  cv::Mat low_m;     // CV_32FC1: lowest point in the cell (m), NaN = unobserved or filled
  cv::Mat rgb;       // CV_8UC3: colour (R, G, B) of the highest point; 0 where unobserved or no colour
  // CV_8UC1: brightness (R + G + B) / 3 of the darkest point; 0 where unobserved or no colour. A
  // sub-millimetre gap between two flush tops shows as a dark point (a side wall or the table in
  // shadow) in a cell whose top is bright.
  cv::Mat min_brightness;
  cv::Mat count;  // CV_8UC1: points in the cell (saturates at 255); 0 with a height = filled
  int observed_cells = 0;
  int filled_cells = 0;
  Eigen::Vector3d p_WC = Eigen::Vector3d::Zero();  // the viewpoint (shadows fall away from it)
};

class HeightmapStage {
 public:
  // Throws std::invalid_argument naming the field when the grid or configuration is unusable.
  HeightmapStage(const models::HeightmapGrid& grid, const HeightmapConfig& config);

  // Per-cell accumulators, interleaved and laid out along the image's scan direction so that
  // consecutive points touch neighbouring memory; one extra bin takes the points off the grid.
  struct Scratch {
    struct Bin {
      float top, low;
      std::uint32_t rgb;    // R | G << 8 | B << 16 of the top point
      std::uint16_t count;  // wraps only in the off-grid bin, which is never read
      std::uint16_t dark;   // R + G + B of the darkest point
    };
    std::vector<Bin> bins;
  };

  const models::HeightmapGrid& grid() const { return grid_; }
  Heightmap AllocateOutput() const;  // configure time
  Scratch AllocateScratch() const;

  // Run time: no allocation, no throw. `rgb` is the frame's colour image (CV_8UC3, the image
  // the cloud's pixel indices refer to) or empty.
  void Calc(const PointCloud& cloud, const cv::Mat& rgb, Scratch* scratch, Heightmap* out) const;

 private:
  models::HeightmapGrid grid_;
  HeightmapConfig config_;
};

}  // namespace foresight::perception
