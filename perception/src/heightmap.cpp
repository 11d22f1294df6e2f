#include "foresight/perception/heightmap.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <limits>

#include "config_check.hpp"

namespace foresight::perception {

HeightmapStage::HeightmapStage(const models::HeightmapGrid& grid, const HeightmapConfig& config)
    : grid_(grid), config_(config) {
  internal::RequireConfig(grid.rows >= 1 && grid.rows <= 4096, "grid.rows", grid.rows, "1 .. 4096");
  internal::RequireConfig(grid.cols >= 1 && grid.cols <= 4096, "grid.cols", grid.cols, "1 .. 4096");
  internal::RequireConfig(grid.resolution_m > 0.0 && std::isfinite(grid.resolution_m), "grid.resolution_m",
                          grid.resolution_m, "a finite value > 0");
  internal::RequireConfig(config.fill_min_neighbours >= 1 && config.fill_min_neighbours <= 8,
                          "heightmap.fill_min_neighbours", config.fill_min_neighbours, "1 .. 8");
}

Heightmap HeightmapStage::AllocateOutput() const {
  Heightmap h;
  h.height_m.create(grid_.rows, grid_.cols, CV_32FC1);
  h.low_m.create(grid_.rows, grid_.cols, CV_32FC1);
  h.rgb.create(grid_.rows, grid_.cols, CV_8UC3);
  h.count.create(grid_.rows, grid_.cols, CV_8UC1);
  h.min_brightness.create(grid_.rows, grid_.cols, CV_8UC1);
  return h;
}

HeightmapStage::Scratch HeightmapStage::AllocateScratch() const {
  Scratch s;
  s.bins.resize(static_cast<std::size_t>(grid_.rows) * static_cast<std::size_t>(grid_.cols) + 1);
  return s;
}

namespace {

// Bins points [0, n) of a cloud: the top, its packed colour and the low per bin. kContinuous:
// the colour image is one block (else each pixel is found by row).
template <bool kContinuous>
void BinPoints(const PointCloud& cloud, const cv::Mat& rgb, const models::HeightmapGrid& grid, std::size_t row_stride,
               std::size_t col_stride, HeightmapStage::Scratch::Bin* bins) {
  // Chunks: bin indices first (branch-free; points off the grid go to the extra bin), then the
  // updates (branch-free: max and selects).
  const auto inv_res = static_cast<float>(1.0 / grid.resolution_m);
  const auto x0 = static_cast<float>(grid.workspace.x_min_m), y0 = static_cast<float>(grid.workspace.y_min_m);
  const auto rows = static_cast<float>(grid.rows), cols = static_cast<float>(grid.cols);
  const std::size_t off_grid = static_cast<std::size_t>(grid.rows) * static_cast<std::size_t>(grid.cols);
  const bool has_rgb = !rgb.empty();
  const std::uint8_t zero[3] = {0, 0, 0};
  constexpr int kChunk = 64;
  std::array<std::size_t, kChunk> index{};
  for (int i0 = 0; i0 < cloud.size; i0 += kChunk) {
    const int m = std::min(kChunk, cloud.size - i0);
    for (int j = 0; j < m; ++j) {
      const auto i = static_cast<std::size_t>(i0) + static_cast<std::size_t>(j);
      const float fr = (cloud.x_m[i] - x0) * inv_res + 0.5f;
      const float fc = (cloud.y_m[i] - y0) * inv_res + 0.5f;
      const bool on_grid = fr >= 0.0f && fc >= 0.0f && fr < rows && fc < cols;  // NaN fails
      // Through int: a float to unsigned 64-bit conversion is a branchy sequence on x86-64.
      const auto r = static_cast<std::size_t>(static_cast<int>(on_grid ? fr : 0.0f));
      const auto c = static_cast<std::size_t>(static_cast<int>(on_grid ? fc : 0.0f));
      index[static_cast<std::size_t>(j)] = on_grid ? r * row_stride + c * col_stride : off_grid;
    }
    for (int j = 0; j < m; ++j) {
      const auto i = static_cast<std::size_t>(i0) + static_cast<std::size_t>(j);
      HeightmapStage::Scratch::Bin& bin = bins[index[static_cast<std::size_t>(j)]];
      const float z = cloud.z_m[i];
      const std::int32_t p = cloud.pixel[i];
      const std::uint8_t* src = !has_rgb      ? zero
                                : kContinuous ? rgb.ptr<std::uint8_t>() + 3 * static_cast<std::size_t>(p)
                                              : rgb.ptr<std::uint8_t>(p / rgb.cols) + 3 * (p % rgb.cols);
      const std::uint32_t colour =
          src[0] | (static_cast<std::uint32_t>(src[1]) << 8) | (static_cast<std::uint32_t>(src[2]) << 16);
      // The colour follows the top: a mask select (a branch here mispredicts about a third of
      // the time, as consecutive points alternate between the cells they share).
      const std::uint32_t higher = 0u - static_cast<std::uint32_t>(z > bin.top);
      bin.rgb = (colour & higher) | (bin.rgb & ~higher);
      bin.top = std::max(bin.top, z);
      bin.low = std::min(bin.low, z);
      bin.dark = std::min(bin.dark, static_cast<std::uint16_t>(src[0] + src[1] + src[2]));
      ++bin.count;
    }
  }
}

}  // namespace

void HeightmapStage::Calc(const PointCloud& cloud, const cv::Mat& rgb, Scratch* scratch, Heightmap* out) const {
  const int rows = grid_.rows, cols = grid_.cols;
  const std::size_t cells = static_cast<std::size_t>(rows) * static_cast<std::size_t>(cols);
  using Bin = Scratch::Bin;
  Bin* bins = scratch->bins.data();
  std::fill_n(bins, cells + 1,
              Bin{-std::numeric_limits<float>::infinity(), std::numeric_limits<float>::infinity(), 0, 0, 0xffff});

  // Bin every point into the cell centred nearest to it. When the image's u axis runs along
  // world x (grid rows), bins are column-major.
  const Eigen::Vector3d u_W = cloud.X_WC.linear().col(0);
  const bool column_major = std::abs(u_W.x()) >= std::abs(u_W.y());
  const std::size_t row_stride = column_major ? 1 : static_cast<std::size_t>(cols);
  const std::size_t col_stride = column_major ? static_cast<std::size_t>(rows) : 1;
  if (rgb.empty() || rgb.isContinuous()) {
    BinPoints<true>(cloud, rgb, grid_, row_stride, col_stride, bins);
  } else {
    BinPoints<false>(cloud, rgb, grid_, row_stride, col_stride, bins);
  }

  // Into the row-major output maps.
  float* top = out->height_m.ptr<float>();
  float* low = out->low_m.ptr<float>();
  std::uint8_t* colour = out->rgb.ptr<std::uint8_t>();
  std::uint8_t* count = out->count.ptr<std::uint8_t>();
  std::uint8_t* dark = out->min_brightness.ptr<std::uint8_t>();
  constexpr float kNaN = std::numeric_limits<float>::quiet_NaN();
  for (int r = 0; r < rows; ++r) {
    for (int c = 0; c < cols; ++c) {
      const Bin& bin = bins[static_cast<std::size_t>(r) * row_stride + static_cast<std::size_t>(c) * col_stride];
      const std::size_t k = static_cast<std::size_t>(r) * static_cast<std::size_t>(cols) + static_cast<std::size_t>(c);
      top[k] = bin.top, low[k] = bin.low, count[k] = static_cast<std::uint8_t>(std::min<std::uint32_t>(bin.count, 255));
      dark[k] = bin.count > 0 ? static_cast<std::uint8_t>(bin.dark / 3) : 0;
      colour[3 * k] = static_cast<std::uint8_t>(bin.rgb), colour[3 * k + 1] = static_cast<std::uint8_t>(bin.rgb >> 8);
      colour[3 * k + 2] = static_cast<std::uint8_t>(bin.rgb >> 16);
    }
  }

  // Unobserved cells: filled from observed 8-neighbours when enough exist (holes inside a
  // surface), with the lower median so that a hole on an edge sides with the table; else NaN.
  int observed = 0, filled = 0;
  for (int r = 0; r < rows; ++r) {
    for (int c = 0; c < cols; ++c) {
      const std::size_t k = static_cast<std::size_t>(r) * static_cast<std::size_t>(cols) + static_cast<std::size_t>(c);
      if (count[k] > 0) {
        ++observed;
        continue;
      }
      std::array<float, 8> h{};
      std::size_t best = k;
      int n = 0;
      for (int dr = -1; dr <= 1; ++dr) {
        for (int dc = -1; dc <= 1; ++dc) {
          const int rr = r + dr, cc = c + dc;
          if ((dr == 0 && dc == 0) || rr < 0 || cc < 0 || rr >= rows || cc >= cols) continue;
          const std::size_t q =
              static_cast<std::size_t>(rr) * static_cast<std::size_t>(cols) + static_cast<std::size_t>(cc);
          if (count[q] == 0) continue;
          h[static_cast<std::size_t>(n++)] = top[q];
          if (best == k || top[q] > top[best]) best = q;
        }
      }
      low[k] = kNaN;
      if (n < config_.fill_min_neighbours) {
        top[k] = kNaN;
        continue;
      }
      for (int i = 1; i < n; ++i) {  // insertion sort of at most 8 values
        for (int j = i; j > 0 && h[static_cast<std::size_t>(j)] < h[static_cast<std::size_t>(j - 1)]; --j) {
          std::swap(h[static_cast<std::size_t>(j)], h[static_cast<std::size_t>(j - 1)]);
        }
      }
      top[k] = h[static_cast<std::size_t>((n - 1) / 2)];
      colour[3 * k] = colour[3 * best], colour[3 * k + 1] = colour[3 * best + 1],
                 colour[3 * k + 2] = colour[3 * best + 2];
      ++filled;
    }
  }
  out->p_WC = cloud.X_WC.translation();
  out->observed_cells = observed;
  out->filled_cells = filled;
}

}  // namespace foresight::perception
