#include "foresight/perception/segmentation.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <limits>

#include "config_check.hpp"

namespace foresight::perception {
namespace {

std::int32_t Find(std::int32_t* parent, std::int32_t k) {
  while (parent[k] != k) {
    parent[k] = parent[parent[k]];  // path halving
    k = parent[k];
  }
  return k;
}

void Unite(std::int32_t* parent, std::int32_t a, std::int32_t b) {
  a = Find(parent, a), b = Find(parent, b);
  if (a != b) parent[std::max(a, b)] = std::min(a, b);
}

// Whether observed cell k shows a gap: no point, a point far below its top, or (dark_ratio > 0)
// a point much darker than its top.
bool GapLike(const Heightmap& hm, std::int32_t k, double gap_depth_m, double dark_ratio) {
  const std::uint8_t* rgb = hm.rgb.ptr<std::uint8_t>() + 3 * static_cast<std::ptrdiff_t>(k);
  const double top_brightness = (rgb[0] + rgb[1] + rgb[2]) / 3.0;
  return hm.count.ptr<std::uint8_t>()[k] == 0 || hm.height_m.ptr<float>()[k] - hm.low_m.ptr<float>()[k] > gap_depth_m ||
         hm.min_brightness.ptr<std::uint8_t>()[k] < dark_ratio * top_brightness;
}

constexpr int kSeamDirections = 12;  // every 15 degrees
constexpr int kSeamSideCells = 3;    // how far to either side of a seam the foreground must reach

}  // namespace

SegmentationStage::SegmentationStage(const models::HeightmapGrid& grid, const SegmentationConfig& config)
    : grid_(grid), config_(config) {
  internal::RequireConfig(config.height_step_m > 0.0 && std::isfinite(config.height_step_m),
                          "segmentation.height_step_m", config.height_step_m, "a finite value > 0");
  internal::RequireConfig(config.gap_depth_m > 0.0 && std::isfinite(config.gap_depth_m), "segmentation.gap_depth_m",
                          config.gap_depth_m, "> 0");
  internal::RequireConfig(config.chroma_tolerance > 0.0 && config.chroma_tolerance < 1.0,
                          "segmentation.chroma_tolerance", config.chroma_tolerance, "in (0, 1)");
  internal::RequireConfig(config.gap_dark_ratio >= 0.0 && config.gap_dark_ratio < 1.0, "segmentation.gap_dark_ratio",
                          config.gap_dark_ratio, "in [0, 1)");
  internal::RequireConfig(config.brightness_ratio >= 1.0 && std::isfinite(config.brightness_ratio),
                          "segmentation.brightness_ratio", config.brightness_ratio, ">= 1");
  internal::RequireConfig(config.min_fragment_cells >= 0, "segmentation.min_fragment_cells", config.min_fragment_cells,
                          ">= 0");
  internal::RequireConfig(config.min_object_cells >= 1, "segmentation.min_object_cells", config.min_object_cells,
                          ">= 1");
  internal::RequireConfig(config.max_instances >= 1, "segmentation.max_instances", config.max_instances, ">= 1");
  internal::RequireConfig(config.seam_half_length_cells >= 0 && config.seam_half_length_cells <= 32,
                          "segmentation.seam_half_length_cells", config.seam_half_length_cells, "0 .. 32");
  internal::RequireConfig(config.seam_min_gap_cells >= 1, "segmentation.seam_min_gap_cells", config.seam_min_gap_cells,
                          ">= 1");
  // Seam lines: per direction, the cells t = -h .. h steps along its major axis, the minor one
  // rounded (so every cell is distinct).
  const int h = config_.seam_half_length_cells;
  for (int d = 0; d < kSeamDirections && h > 0; ++d) {
    const double a = models::kPi * d / kSeamDirections, dr = std::sin(a), dc = std::cos(a);
    const bool rows_major = std::abs(dr) > std::abs(dc);
    for (int t = -h; t <= h; ++t) {
      const auto minor = static_cast<std::int8_t>(std::lround(t * (rows_major ? dc / dr : dr / dc)));
      const auto major = static_cast<std::int8_t>(t);
      seam_offsets_.push_back(rows_major ? std::array<std::int8_t, 2>{major, minor}
                                         : std::array<std::int8_t, 2>{minor, major});
    }
    for (const double side : {-1.0, 1.0}) {
      const double across = side * kSeamSideCells;
      seam_sides_.push_back(
          {static_cast<std::int8_t>(std::lround(across * dc)), static_cast<std::int8_t>(std::lround(-across * dr))});
    }
  }
}

Segmentation SegmentationStage::AllocateOutput() const {
  Segmentation s;
  s.labels.create(grid_.rows, grid_.cols, CV_32SC1);
  const auto cells = static_cast<std::size_t>(grid_.rows) * static_cast<std::size_t>(grid_.cols);
  s.cells.resize(2 * cells);
  s.ranges.resize(4 * static_cast<std::size_t>(config_.max_instances));
  return s;
}

SegmentationScratch SegmentationStage::AllocateScratch() const {
  const auto cells = static_cast<std::size_t>(grid_.rows) * static_cast<std::size_t>(grid_.cols);
  SegmentationScratch s;
  s.parent.resize(cells);
  s.root_label.resize(cells);
  s.queue.resize(cells);
  s.area.resize(cells + 1);
  s.order.resize(cells + 1);
  s.touch.resize(cells + 1);
  s.gap.resize(cells);
  return s;
}

void SegmentationStage::MarkSeams(const Heightmap& hm, const ForegroundMask& fg, std::uint8_t* gap) const {
  const int rows = grid_.rows, cols = grid_.cols;
  const std::uint8_t* mask = fg.mask.ptr<std::uint8_t>();
  for (int k = 0; k < rows * cols; ++k) {
    gap[k] = mask[k] != 0 && GapLike(hm, k, config_.gap_depth_m, config_.gap_dark_ratio) ? 1 : 0;
  }
  if (seam_offsets_.empty()) return;
  // A foreground cell without evidence of its own is on a seam when a line through it is dense in
  // evidence (only cells with evidence nearby can be; the count stops once it is enough).
  const int n = 2 * config_.seam_half_length_cells + 1;
  for (int r = 0; r < rows; ++r) {
    for (int c = 0; c < cols; ++c) {
      const int k = r * cols + c;
      if (mask[k] == 0 || gap[k] != 0) continue;
      for (int d = 0; d < kSeamDirections && gap[k] == 0; ++d) {
        // A seam runs between two objects that colour and height cannot tell apart: foreground
        // on both sides of it that would join (an outline has the table on one side; objects of
        // two colours are apart anyway), and its line stays on the foreground (a line that leaves
        // it crosses an outline, as one across a narrow part of one object does).
        std::array<int, 2> side_cell{};
        bool inside = true;
        for (int side = 0; side < 2 && inside; ++side) {
          const std::array<std::int8_t, 2>& o = seam_sides_[static_cast<std::size_t>(2 * d + side)];
          const int rr = r + o[0], cc = c + o[1];
          inside = rr >= 0 && cc >= 0 && rr < rows && cc < cols && mask[rr * cols + cc] != 0;
          side_cell[static_cast<std::size_t>(side)] = rr * cols + cc;
        }
        inside = inside && Joins(hm, side_cell[0], side_cell[1]);
        int hits = 0;
        for (int t = 0; t < n && inside; ++t) {
          const std::array<std::int8_t, 2>& o = seam_offsets_[static_cast<std::size_t>(d * n + t)];
          const int rr = r + o[0], cc = c + o[1];
          inside = rr >= 0 && cc >= 0 && rr < rows && cc < cols && mask[rr * cols + cc] != 0;
          hits += inside && gap[rr * cols + cc] == 1 ? 1 : 0;
        }
        if (inside && hits >= config_.seam_min_gap_cells) gap[k] = 2;
      }
    }
  }
}

bool SegmentationStage::Joins(const Heightmap& hm, int a, int b) const {
  const float* top = hm.height_m.ptr<float>();
  if (config_.method == SegmentationMethod::kConnected) return true;
  if (std::abs(top[a] - top[b]) > config_.height_step_m) return false;
  if (config_.method != SegmentationMethod::kColour) return true;
  // Chromaticity is shading-invariant; brightness may vary by a bounded ratio across faces.
  const std::uint8_t* ca = hm.rgb.ptr<std::uint8_t>() + 3 * a;
  const std::uint8_t* cb = hm.rgb.ptr<std::uint8_t>() + 3 * b;
  const int sa = ca[0] + ca[1] + ca[2], sb = cb[0] + cb[1] + cb[2];
  if (sa == 0 && sb == 0) return true;  // no colour: depth cues only
  if (sa == 0 || sb == 0) return false;
  if (std::max(sa, sb) > config_.brightness_ratio * std::min(sa, sb)) return false;
  const double dr = static_cast<double>(ca[0]) / sa - static_cast<double>(cb[0]) / sb;
  const double dg = static_cast<double>(ca[1]) / sa - static_cast<double>(cb[1]) / sb;
  return dr * dr + dg * dg <= config_.chroma_tolerance * config_.chroma_tolerance;
}

void SegmentationStage::Calc(const Heightmap& hm, const ForegroundMask& fg, SegmentationScratch* scratch,
                             Segmentation* out) const {
  const int rows = grid_.rows, cols = grid_.cols, cells = rows * cols;
  const std::uint8_t* mask = fg.mask.ptr<std::uint8_t>();
  std::int32_t* label = out->labels.ptr<std::int32_t>();
  std::int32_t* parent = scratch->parent.data();
  std::int32_t* root_label = scratch->root_label.data();
  std::int32_t* queue = scratch->queue.data();
  std::int32_t* area = scratch->area.data();
  const bool gaps = config_.method != SegmentationMethod::kConnected;
  // A core cell is observed foreground (not filled from neighbours) and, when depth edges are
  // used, shows no gap and lies on no seam (MarkSeams' map holds both).
  const std::uint8_t* count = hm.count.ptr<std::uint8_t>();
  std::uint8_t* gap = scratch->gap.data();
  if (gaps) MarkSeams(hm, fg, gap);
  auto core = [&](int k) { return mask[k] != 0 && count[k] > 0 && !(gaps && gap[k] != 0); };

  // 1. Union-find over core cells joined to their right and lower neighbours.
  for (int k = 0; k < cells; ++k) parent[k] = k, label[k] = -1, root_label[k] = -1;
  for (int r = 0; r < rows; ++r) {
    for (int c = 0; c < cols; ++c) {
      const int k = r * cols + c;
      if (!core(k)) continue;
      if (c + 1 < cols && core(k + 1) && Joins(hm, k, k + 1)) Unite(parent, k, k + 1);
      if (r + 1 < rows && core(k + cols) && Joins(hm, k, k + cols)) Unite(parent, k, k + cols);
    }
  }
  int num = 0, head = 0, tail = 0;
  for (int k = 0; k < cells; ++k) {
    if (!core(k)) continue;
    const int root = Find(parent, k);
    if (root_label[root] < 0) root_label[root] = num++;
    label[k] = root_label[root];
    queue[tail++] = k;
  }

  // 2. Non-core foreground cells (gaps, edges) go to the nearest core by breadth-first growth;
  // those no core reaches become instances of their own.
  auto grow = [&]() {
    while (head < tail) {
      const int k = queue[head++];
      const int r = k / cols, c = k % cols;
      const int nbr[4] = {c > 0 ? k - 1 : -1, c + 1 < cols ? k + 1 : -1, r > 0 ? k - cols : -1,
                          r + 1 < rows ? k + cols : -1};
      for (int q : nbr) {
        if (q >= 0 && mask[q] != 0 && label[q] < 0) {
          label[q] = label[k];
          queue[tail++] = q;
        }
      }
    }
  };
  grow();
  for (int k = 0; k < cells; ++k) {
    if (mask[k] != 0 && label[k] < 0) {
      label[k] = num++;
      queue[tail++] = k;
      grow();
    }
  }

  // 3. Fragments merge into the neighbour they share most edges with; isolated small pieces go.
  std::fill_n(area, num, 0);
  for (int k = 0; k < cells; ++k) {
    if (label[k] >= 0) ++area[label[k]];
  }
  for (int i = 0; i < tail; ++i) {  // queue holds every labelled cell once
    const int k = queue[i];
    const int l = label[k];
    if (l < 0 || area[l] >= config_.min_fragment_cells) continue;
    // Count the neighbouring labels around this fragment: flood its cells from k.
    std::array<std::int32_t, 16> nbr_label{};
    std::array<std::int32_t, 16> nbr_count{};
    int num_nbr = 0;
    int stack_top = 0;
    std::int32_t* stack = scratch->order.data();
    std::int32_t* member = scratch->touch.data();
    stack[stack_top++] = k;
    label[k] = -2 - l;  // visiting mark
    int members = 0;
    while (stack_top > 0) {
      const int p = stack[--stack_top];
      member[members++] = p;
      const int r = p / cols, c = p % cols;
      const int nbr[4] = {c > 0 ? p - 1 : -1, c + 1 < cols ? p + 1 : -1, r > 0 ? p - cols : -1,
                          r + 1 < rows ? p + cols : -1};
      for (int q : nbr) {
        if (q < 0) continue;
        if (label[q] == l) {
          label[q] = -2 - l;
          stack[stack_top++] = q;
        } else if (label[q] >= 0) {
          int j = 0;
          while (j < num_nbr && nbr_label[static_cast<std::size_t>(j)] != label[q]) ++j;
          if (j == num_nbr && num_nbr < 16) nbr_label[static_cast<std::size_t>(num_nbr++)] = label[q];
          if (j < num_nbr) ++nbr_count[static_cast<std::size_t>(j)];
        }
      }
    }
    int best = -1;
    for (int j = 0; j < num_nbr; ++j) {
      if (best < 0 || nbr_count[static_cast<std::size_t>(j)] > nbr_count[static_cast<std::size_t>(best)]) best = j;
    }
    const int into = best >= 0 ? nbr_label[static_cast<std::size_t>(best)] : -1;
    for (int m = 0; m < members; ++m) label[member[m]] = into;
    if (into >= 0) area[into] += members;
    area[l] = 0;
  }

  // 4. Instances in order of decreasing area, at most max_instances, each at least
  // min_object_cells; their cells listed contiguously.
  std::int32_t* order = scratch->order.data();
  int kept = 0;
  for (int l = 0; l < num; ++l) {
    if (area[l] >= config_.min_object_cells) order[kept++] = l;
  }
  std::sort(order, order + kept,
            [area](std::int32_t a, std::int32_t b) { return area[a] > area[b] || (area[a] == area[b] && a < b); });
  kept = std::min(kept, config_.max_instances);
  std::fill_n(root_label, num, -1);
  for (int i = 0; i < kept; ++i) root_label[order[i]] = i;
  std::int32_t* start = scratch->touch.data();
  std::fill_n(start, kept + 1, 0);
  for (int k = 0; k < cells; ++k) {
    const int l = label[k] >= 0 ? root_label[label[k]] : -1;
    label[k] = l;
    if (l >= 0) ++start[l + 1];
  }
  for (int i = 0; i < kept; ++i) {
    start[i + 1] += start[i];
    out->ranges[static_cast<std::size_t>(i)] = {start[i], start[i]};
  }
  for (int k = 0; k < cells; ++k) {
    if (label[k] >= 0) out->cells[static_cast<std::size_t>(out->ranges[static_cast<std::size_t>(label[k])].end++)] = k;
  }
  out->num_instances = kept;
  out->used_cells = kept > 0 ? out->ranges[static_cast<std::size_t>(kept - 1)].end : 0;
}

bool Segmentation::SplitInstance(int i, std::span<const std::int32_t> piece_cells,
                                 std::span<const std::int32_t> piece_offsets, int num_pieces) {
  if (num_instances + num_pieces - 1 > static_cast<int>(ranges.size())) return false;
  const std::int32_t begin = ranges[static_cast<std::size_t>(i)].begin;
  std::int32_t* dst = cells.data() + begin;
  std::int32_t* label = labels.ptr<std::int32_t>();
  for (int piece = 0; piece < num_pieces; ++piece) {
    const int id = piece == 0 ? i : num_instances++;
    const std::int32_t b = piece_offsets[static_cast<std::size_t>(piece)];
    const std::int32_t e = piece_offsets[static_cast<std::size_t>(piece) + 1];
    ranges[static_cast<std::size_t>(id)] = {begin + b, begin + e};
    for (std::int32_t j = b; j < e; ++j) {
      dst[j] = piece_cells[static_cast<std::size_t>(j)];
      label[dst[j]] = id;
    }
  }
  return true;
}

bool Segmentation::ReplaceCells(int i, std::span<const std::int32_t> new_cells) {
  if (used_cells + static_cast<std::int32_t>(new_cells.size()) > static_cast<std::int32_t>(cells.size())) return false;
  std::copy(new_cells.begin(), new_cells.end(), cells.begin() + used_cells);
  ranges[static_cast<std::size_t>(i)] = {used_cells, used_cells + static_cast<std::int32_t>(new_cells.size())};
  used_cells += static_cast<std::int32_t>(new_cells.size());
  return true;
}

WatershedSplitter::WatershedSplitter(const models::HeightmapGrid& grid) : grid_(grid) {}

WatershedSplitter::Scratch WatershedSplitter::AllocateScratch() const {
  const auto n = static_cast<std::size_t>(grid_.rows + 2) * static_cast<std::size_t>(grid_.cols + 2);
  Scratch s;
  s.distance.resize(n);
  s.label.resize(n);
  s.next.resize(n);
  s.bucket.resize(3 * static_cast<std::size_t>(std::max(grid_.rows, grid_.cols)) + 8);
  s.stack.resize(n);
  return s;
}

int WatershedSplitter::Split(std::span<const std::int32_t> cells, double level, int max_pieces, int min_piece_cells,
                             Scratch* s, std::span<std::int32_t> piece_cells,
                             std::span<std::int32_t> piece_offsets) const {
  if (cells.empty() || max_pieces < 2) return 1;
  const int cols = grid_.cols;
  // Local window: the instance's bounding box with a one-cell margin (background).
  int r0 = grid_.rows, r1 = -1, c0 = cols, c1 = -1;
  for (std::int32_t k : cells) {
    r0 = std::min(r0, k / cols), r1 = std::max(r1, k / cols), c0 = std::min(c0, k % cols), c1 = std::max(c1, k % cols);
  }
  const int w = c1 - c0 + 3, h = r1 - r0 + 3;
  auto local = [&](std::int32_t k) { return (k / cols - r0 + 1) * w + (k % cols - c0 + 1); };
  std::int32_t* d = s->distance.data();
  std::int32_t* lab = s->label.data();
  constexpr std::int32_t kFar = std::numeric_limits<std::int32_t>::max() / 4;
  std::fill_n(d, w * h, 0);
  std::fill_n(lab, w * h, -1);
  for (std::int32_t k : cells) d[local(k)] = kFar;

  // Chamfer 3-4 distance to the background, two passes.
  for (int y = 1; y < h - 1; ++y) {
    for (int x = 1; x < w - 1; ++x) {
      int& v = d[y * w + x];
      if (v == 0) continue;
      v = std::min(
          {v, d[y * w + x - 1] + 3, d[(y - 1) * w + x] + 3, d[(y - 1) * w + x - 1] + 4, d[(y - 1) * w + x + 1] + 4});
    }
  }
  int max_d = 0;
  for (int y = h - 2; y >= 1; --y) {
    for (int x = w - 2; x >= 1; --x) {
      int& v = d[y * w + x];
      if (v == 0) continue;
      v = std::min(
          {v, d[y * w + x + 1] + 3, d[(y + 1) * w + x] + 3, d[(y + 1) * w + x + 1] + 4, d[(y + 1) * w + x - 1] + 4});
      max_d = std::max(max_d, v);
    }
  }

  // Markers: 8-connected parts of {d >= level * max_d}.
  const auto threshold = static_cast<std::int32_t>(std::ceil(level * max_d));
  std::int32_t* stack = s->stack.data();
  int markers = 0;
  for (std::int32_t k : cells) {
    const int p0 = local(k);
    if (d[p0] < threshold || lab[p0] >= 0) continue;
    if (markers == max_pieces) return 1;
    int top = 0;
    stack[top++] = p0;
    lab[p0] = markers;
    while (top > 0) {
      const int p = stack[--top];
      for (int dy = -1; dy <= 1; ++dy) {
        for (int dx = -1; dx <= 1; ++dx) {
          const int q = p + dy * w + dx;
          if (d[q] >= threshold && d[q] > 0 && lab[q] < 0) {
            lab[q] = markers;
            stack[top++] = q;
          }
        }
      }
    }
    ++markers;
  }
  if (markers < 2) return 1;

  // Flood from the markers in order of decreasing distance (bucket queue, -2 = queued).
  std::int32_t* next = s->next.data();
  std::int32_t* bucket = s->bucket.data();
  std::fill_n(bucket, max_d + 1, -1);
  int level_d = max_d;
  auto push = [&](int q) {
    lab[q] = -2;
    next[q] = bucket[d[q]];
    bucket[d[q]] = q;
    level_d = std::max(level_d, d[q]);  // a neighbour above the current level is popped next
  };
  auto push_neighbours = [&](int p) {
    for (int q : {p - 1, p + 1, p - w, p + w}) {
      if (d[q] > 0 && lab[q] == -1) push(q);
    }
  };
  for (std::int32_t k : cells) {
    if (lab[local(k)] >= 0) push_neighbours(local(k));
  }
  while (level_d >= 0) {
    const int p = bucket[level_d];
    if (p < 0) {
      --level_d;
      continue;
    }
    bucket[level_d] = next[p];
    int best = -1;
    for (int q : {p - 1, p + 1, p - w, p + w}) {
      if (lab[q] >= 0 && (best < 0 || d[q] > d[best])) best = q;
    }
    lab[p] = lab[best];
    push_neighbours(p);
  }

  // Pieces, contiguous; a piece below min_piece_cells rejects the split.
  std::int32_t* offsets = piece_offsets.data();
  std::fill_n(offsets, markers + 1, 0);
  for (std::int32_t k : cells) {
    // A part of the instance that no marker's flood reaches (joined to the rest only diagonally,
    // or not at all) has no piece: no split.
    if (lab[local(k)] < 0) return 1;
    ++offsets[lab[local(k)] + 1];
  }
  for (int i = 0; i < markers; ++i) {
    if (offsets[i + 1] < min_piece_cells) return 1;
    offsets[i + 1] += offsets[i];
  }
  std::int32_t* fill = stack;
  std::copy_n(offsets, markers, fill);
  for (std::int32_t k : cells) piece_cells[static_cast<std::size_t>(fill[lab[local(k)]]++)] = k;
  return markers;
}

GapLineSplitter::GapLineSplitter(const models::HeightmapGrid& grid, double gap_depth_m, double gap_dark_ratio,
                                 int directions)
    : grid_(grid), gap_depth_m_(gap_depth_m), gap_dark_ratio_(gap_dark_ratio), directions_(std::max(1, directions)) {}

GapLineSplitter::Scratch GapLineSplitter::AllocateScratch() const {
  const std::size_t positions = 2 * (static_cast<std::size_t>(grid_.rows) + static_cast<std::size_t>(grid_.cols)) + 8;
  return {std::vector<std::int32_t>(positions), std::vector<std::int32_t>(positions)};
}

int GapLineSplitter::Split(std::span<const std::int32_t> cells, const Heightmap& hm, double min_evidence,
                           int min_piece_cells, Scratch* s, std::span<std::int32_t> piece_cells,
                           std::span<std::int32_t> piece_offsets, double* best_evidence_out) const {
  const int cols = grid_.cols;
  const int n = static_cast<int>(cells.size());
  if (n < 2 * min_piece_cells) return 1;
  auto gap_like = [&](std::int32_t k) { return GapLike(hm, k, gap_depth_m_, gap_dark_ratio_); };
  // Principal axis of the cells (in cell units).
  double sr = 0.0, sc = 0.0, srr = 0.0, scc = 0.0, src = 0.0;
  for (std::int32_t k : cells) {
    const int row = k / cols, col = k % cols;  // of the flattened cell index
    const double r = row, c = col;
    sr += r, sc += c, srr += r * r, scc += c * c, src += r * c;
  }
  const double mr = sr / n, mc = sc / n;
  const double axis = 0.5 * std::atan2(2.0 * (src / n - mr * mc), srr / n - mr * mr - (scc / n - mc * mc));
  // Per direction: a histogram of line positions; the best position has the largest gap
  // fraction with enough cells on both sides.
  double best_evidence = -1.0, best_cut = 0.0;
  std::array<double, 2> best_normal{};
  const auto positions = static_cast<int>(s->total.size());
  for (int d = 0; d < directions_; ++d) {  // starting across the principal axis
    const double angle = axis + models::kPi * d / directions_;
    const double nr = std::cos(angle), nc = std::sin(angle);
    const double offset = 0.5 * positions;
    std::fill(s->total.begin(), s->total.end(), 0);
    std::fill(s->gaps.begin(), s->gaps.end(), 0);
    for (std::int32_t k : cells) {
      const int row = k / cols, col = k % cols;
      const int bin = static_cast<int>(std::lround((row - mr) * nr + (col - mc) * nc + offset));
      if (bin < 0 || bin >= positions) continue;
      ++s->total[static_cast<std::size_t>(bin)];
      s->gaps[static_cast<std::size_t>(bin)] += gap_like(k) ? 1 : 0;
    }
    int below = 0;
    for (int b = 0; b < positions; ++b) {
      const int t = s->total[static_cast<std::size_t>(b)];
      if (t > 0 && below >= min_piece_cells && n - below - t >= min_piece_cells) {
        const double evidence = static_cast<double>(s->gaps[static_cast<std::size_t>(b)]) / t;
        if (evidence > best_evidence) best_evidence = evidence, best_cut = b - offset, best_normal = {nr, nc};
      }
      below += t;
    }
  }
  if (best_evidence_out != nullptr) *best_evidence_out = std::max(0.0, best_evidence);
  if (best_evidence < min_evidence) return 1;
  // The pieces: cells before the line's centre, then the rest.
  int first = 0, last = n;
  for (std::int32_t k : cells) {
    const int row = k / cols, col = k % cols;
    const double d = (row - mr) * best_normal[0] + (col - mc) * best_normal[1];
    piece_cells[static_cast<std::size_t>(d < best_cut ? first++ : --last)] = k;
  }
  piece_offsets[0] = 0, piece_offsets[1] = first, piece_offsets[2] = n;
  return 2;
}

}  // namespace foresight::perception
