// Stage 4: foreground -> object instances, separating objects that touch.
//
// Input: Heightmap and ForegroundMask. Output: Segmentation, a label per cell and each
// instance's cells as one contiguous index list. Neighbouring foreground cells join one instance
// unless a cue separates them (the method decides which cues are used):
//   kConnected   connected foreground only (the baseline);
//   kDepthEdges  + height steps between cells, and "gap" cells (points at the top and far below
//                it in one cell: the table seen between two objects) never join, they are
//                given afterwards to the instance they touch;
//   kColour      + chromaticity and brightness differences (the default cue set);
// With either of the last two, cells on a seam never join either: a seam is a straight run of
// cells dense in gap evidence (a point far below or much darker than the cell's top, or no point
// at all), which is how a sub-millimetre gap between two flush tops of one colour shows at 2 mm
// cells: as a dashed line. The cells between the dashes are on the seam too.
// Fragments below min_fragment_cells merge into the neighbour they share most edges with;
// isolated pieces below min_object_cells are dropped as noise. Splitting same-coloured touching
// objects is the job of WatershedSplitter (a neck between them) and GapLineSplitter (a straight
// gap between them); the pipeline decides when, from the shape fits. Thread safety: Calc and
// Split are const; one scratch per thread.
#pragma once

#include <array>
#include <cstdint>
#include <opencv2/core.hpp>
#include <span>
#include <vector>

#include "foresight/perception/foreground.hpp"
#include "foresight/perception/heightmap.hpp"

namespace foresight::perception {

enum class SegmentationMethod : std::uint8_t { kConnected, kDepthEdges, kColour };

struct SegmentationConfig {
  SegmentationMethod method = SegmentationMethod::kColour;
  double height_step_m = 0.03;  // neighbours whose tops differ more are different objects
  double gap_depth_m = 0.02;    // a cell with points this far below its top sees a gap
  // ... and so does one whose darkest point is below this share of its top's brightness (a side
  // wall or the table in shadow through a gap too narrow to see deep into); 0: not used.
  // (Off by default; FlushNeighbourSplitting in pipeline.hpp turns it on with the seams.)
  double gap_dark_ratio = 0.0;
  // A cell is on a seam when a line of 2 * seam_half_length_cells + 1 cells through it, in one of
  // 12 directions, holds at least seam_min_gap_cells cells with gap evidence; 0 cells: no seams.
  int seam_half_length_cells = 0;
  int seam_min_gap_cells = 3;
  double chroma_tolerance = 0.04;  // max |(r, g) / (r + g + b)| difference within one object
  double brightness_ratio = 1.8;   // max ratio of (r + g + b) within one object (shading)
  int min_fragment_cells = 30;     // smaller pieces merge into a neighbour
  int min_object_cells = 40;       // smaller isolated pieces are noise (160 mm² at 2 mm)
  int max_instances = 64;          // more are dropped, smallest first
};

struct Segmentation {
  struct Range {
    std::int32_t begin = 0, end = 0;
  };
  cv::Mat labels;  // CV_32SC1 rows x cols: -1 background, else the instance 0 .. num_instances-1
  int num_instances = 0;
  // Cells (row * cols + col) of instance i: cells[ranges[i].begin .. ranges[i].end). Capacity
  // 4 * max_instances ranges and twice the grid's cells, so that instances can be split in place
  // (SplitInstance) or given a new cell list (ReplaceCells).
  std::vector<std::int32_t> cells;
  std::vector<Range> ranges;
  std::int32_t used_cells = 0;  // cells[0 .. used_cells) are in use

  std::span<const std::int32_t> InstanceCells(int i) const {
    const Range& r = ranges[static_cast<std::size_t>(i)];
    return {cells.data() + r.begin, static_cast<std::size_t>(r.end - r.begin)};
  }
  // Replaces instance i by `num_pieces` pieces whose cells, contiguous, are `piece_cells`
  // (a permutation of i's cells) split at `piece_offsets`: piece 0 keeps label i, the others
  // get new labels. Returns false (nothing changed) when the range capacity is exhausted.
  bool SplitInstance(int i, std::span<const std::int32_t> piece_cells, std::span<const std::int32_t> piece_offsets,
                     int num_pieces);
  // Gives instance i the cell list `new_cells` (copied after the used cells; labels unchanged).
  // Returns false (nothing changed) when the capacity is exhausted.
  bool ReplaceCells(int i, std::span<const std::int32_t> new_cells);
};

struct SegmentationScratch {
  std::vector<std::int32_t> parent;  // union-find over cells
  std::vector<std::int32_t> root_label;
  std::vector<std::int32_t> queue;
  std::vector<std::int32_t> area;
  std::vector<std::int32_t> order;
  std::vector<std::int32_t> touch;  // shared edges of a fragment with each neighbour
  std::vector<std::uint8_t> gap;    // per cell: 1 gap evidence, 2 on a seam, else 0
};

class SegmentationStage {
 public:
  // Throws std::invalid_argument naming the field when the configuration is unusable.
  SegmentationStage(const models::HeightmapGrid& grid, const SegmentationConfig& config);

  const SegmentationConfig& config() const { return config_; }
  Segmentation AllocateOutput() const;  // configure time
  SegmentationScratch AllocateScratch() const;

  // Run time: no allocation, no throw.
  void Calc(const Heightmap& heightmap, const ForegroundMask& foreground, SegmentationScratch* scratch,
            Segmentation* out) const;

 private:
  bool Joins(const Heightmap& hm, int a, int b) const;
  void MarkSeams(const Heightmap& hm, const ForegroundMask& fg, std::uint8_t* gap) const;

  models::HeightmapGrid grid_;
  SegmentationConfig config_;
  std::vector<std::array<std::int8_t, 2>> seam_offsets_;  // (row, col) per direction, then per cell along it
  std::vector<std::array<std::int8_t, 2>> seam_sides_;    // (row, col) per direction: the cells to either side
};

// Splits one instance's cells by a marker-controlled watershed on their chamfer distance
// transform: markers are the connected parts of {distance >= level * max distance}, flooded in
// order of decreasing distance. Writes the pieces' cells, each piece contiguous, into
// `piece_cells` / `piece_offsets` (capacity: the grid's cell count and max_pieces + 1) and
// returns the number of pieces (1: no split at this level). Run time: no allocation.
class WatershedSplitter {
 public:
  explicit WatershedSplitter(const models::HeightmapGrid& grid);

  struct Scratch {
    std::vector<std::int32_t> distance;  // chamfer 3-4 units, -1 outside the instance
    std::vector<std::int32_t> label;
    std::vector<std::int32_t> next;  // bucket-queue links
    std::vector<std::int32_t> bucket;
    std::vector<std::int32_t> stack;
  };
  Scratch AllocateScratch() const;

  int Split(std::span<const std::int32_t> cells, double level, int max_pieces, int min_piece_cells, Scratch* scratch,
            std::span<std::int32_t> piece_cells, std::span<std::int32_t> piece_offsets) const;

 private:
  models::HeightmapGrid grid_;
};

// Splits one instance along the straight line across it that sees the most gap evidence: cells
// that hold points far below their top (the table through a gap), points much darker than their
// top (gap_dark_ratio > 0: a narrow gap's side wall) or were not observed (the noise model drops
// pixels at depth edges). Candidate lines run in `directions` directions (every 180 / directions deg
// from the cells' principal axis), one cell apart. When the best line's evidence fraction is at least
// `min_evidence` and both sides keep min_piece_cells, writes the two pieces' cells into
// `piece_cells` with `piece_offsets` = {0, n0, n} and returns 2; else returns 1. Run time: no
// allocation (the histograms live in Scratch).
class GapLineSplitter {
 public:
  GapLineSplitter(const models::HeightmapGrid& grid, double gap_depth_m, double gap_dark_ratio = 0.0,
                  int directions = 12);

  struct Scratch {
    std::vector<std::int32_t> total, gaps;  // per line position
  };
  Scratch AllocateScratch() const;

  // `best_evidence_out` (optional): the best line's evidence fraction, whether it splits or not.
  int Split(std::span<const std::int32_t> cells, const Heightmap& heightmap, double min_evidence, int min_piece_cells,
            Scratch* scratch, std::span<std::int32_t> piece_cells, std::span<std::int32_t> piece_offsets,
            double* best_evidence_out = nullptr) const;

 private:
  models::HeightmapGrid grid_;
  double gap_depth_m_;
  double gap_dark_ratio_;
  int directions_;
};

}  // namespace foresight::perception
