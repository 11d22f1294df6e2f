// Stage 5: one instance's cells -> footprint, SE(2) pose, height and shape-library match.
//
// Input: the instance's cells (Segmentation::InstanceCells) and the Heightmap. Output:
// InstanceEstimate. Every library shape whose area and height are plausible is fitted to the
// instance's boundary cells by Gauss-Newton on a precomputed signed-distance field of its
// outline (robust Huber weights), from starts given by the cells' centroid and principal axes;
// the fits whose boundary residual is competitive are scored by their IoU with the cells. The
// best fit with IoU >= match_min_iou and RMS <= match_max_rms_m names the class and pose; otherwise the object is
// kUnknown and keeps its measured outline: the convex hull of its cells, or, when the hull is not solid enough, a union
// of up to models::kMaxFootprintParts convex parts found by cutting at the deepest concavity. Thread safety: Calc is
// const; one Scratch per thread. Run time: no allocation, no throw.
#pragma once

#include <array>
#include <cstdint>
#include <span>
#include <vector>

#include "foresight/models/geometry.hpp"
#include "foresight/models/shapes.hpp"
#include "foresight/models/workspace.hpp"
#include "foresight/perception/heightmap.hpp"

namespace foresight::perception {

// Defaults calibrated on the published scenes rendered with noise: correct fits have IoU
// >= 0.81 and boundary RMS <= 1.47 mm; regular 5- to 8-gons of a block's size fit the cube or
// cylinder with IoU up to 0.86 but RMS >= 1.80 mm, so the residual decides; measured tops of the
// 45 mm blocks read 46 mm.
struct InstanceFitConfig {
  double match_min_iou = 0.75;        // a library match needs at least this IoU ...
  double match_max_rms_m = 0.00165;   // ... and at most this boundary residual (unweighted RMS)
  double height_tolerance_m = 0.006;  // |measured top - shape height| allowed for a library shape
  double min_area_ratio = 0.6;        // shapes whose area differs more from the cells' are not tried
  double max_area_ratio = 1.6;
  // A cell is foreground when any pixel in it hits the object, so its centre may lie outside
  // the true outline: the boundary cells (a staircase along a slanted edge) lie on average this
  // far inside it (the fit's target), the hull of the cells (its vertices the outermost cells)
  // this far outside it (measured outlines are shrunk by it).
  double boundary_inset_m = 0.0007;
  double hull_outset_m = 0.0003;
  int max_fit_points = 64;  // boundary cells used per fit (evenly subsampled)
  int fit_iterations = 12;  // Gauss-Newton iterations at most: 4 for every start, the rest for the competitive ones
  double huber_m = 0.002;
  double min_solidity = 0.9;  // unknown outlines below this are split into convex parts
};

struct InstanceEstimate {
  models::ShapeClass shape_class = models::ShapeClass::kUnknown;
  // Object frame O: a library shape's body frame, or (kUnknown) the cells' centroid with x along
  // their principal axis.
  models::Pose2 X_WO{};
  models::Footprint footprint_O;                   // the library cross-section, or the measured outline
  double height_m = 0.0;                           // top above the table: median of the visible cells' tops
  double area_m2 = 0.0;                            // of the cells
  models::Vec2 centroid_W = models::Vec2::Zero();  // of the cells
  double match_iou = 0.0;                          // IoU of the best library fit with the cells
  // The best other class scored (0 when no other shape fitted closely enough to be scored).
  models::ShapeClass runner_up_class = models::ShapeClass::kUnknown;
  double runner_up_iou = 0.0;
  double fit_rms_m = 0.0;  // boundary residual of the best fit
  // Touches the grid border, or a quarter of its boundary borders unobserved regions at least 3
  // cells deep on the side facing the viewpoint (missing data, not a hole or its own shadow).
  bool truncated = false;
  std::array<float, 3> mean_rgb{};  // mean colour of the visible cells, 0 .. 255
  int cells = 0;
};

class InstanceFitStage {
 public:
  // Builds the library's distance fields. Throws std::invalid_argument naming the field.
  InstanceFitStage(const models::HeightmapGrid& grid, const InstanceFitConfig& config);

  struct Scratch {
    std::vector<std::uint32_t> stamp;  // membership marks (per call, no clearing)
    std::uint32_t current = 0;
    std::vector<std::int32_t> boundary;
    std::vector<float> heights;
    std::vector<std::int32_t> work;  // cell lists of unknown-outline parts
    std::vector<models::Vec2> points;
  };
  Scratch AllocateScratch() const;

  const InstanceFitConfig& config() const { return config_; }

  // Fits one instance. The first `visible` cells were seen (they give height and colour); the
  // rest, if any, are hidden under an occluder and only complete the shape. Run time: no
  // allocation, no throw.
  void Calc(std::span<const std::int32_t> cells, std::size_t visible, const Heightmap& heightmap, Scratch* scratch,
            InstanceEstimate* out) const;
  void Calc(std::span<const std::int32_t> cells, const Heightmap& heightmap, Scratch* scratch,
            InstanceEstimate* out) const {
    Calc(cells, cells.size(), heightmap, scratch, out);
  }

  // The distance field of one library shape, for tests: signed distance (m, negative inside) of
  // a body-frame point from the shape's outline; far points get a lower bound.
  double ShapeDistance(models::ShapeClass shape_class, const models::Vec2& p_B) const;

 private:
  struct Template {
    models::ShapeClass shape_class = models::ShapeClass::kUnknown;
    int symmetry_order = 1;
    double area_m2 = 0.0;
    double height_m = 0.0;
    models::Vec2 centroid_B = models::Vec2::Zero();
    double principal_angle_B = 0.0;  // of the footprint's second moments
    bool anisotropic = false;
    double origin_m = 0.0;  // the field covers [-origin, +origin]^2
    int size = 0;
    std::vector<float> distance_m;  // size x size, row = y
  };
  struct Fit {
    models::Pose2 pose{};
    double rms_m = 0.0;
    double iou = 0.0;
  };
  double Lookup(const Template& t, double qx, double qy, double* gx, double* gy) const;
  Fit FitTemplate(const Template& t, const models::Pose2& start, std::span<const models::Vec2> points,
                  int iterations) const;
  double Iou(const Template& t, const models::Pose2& pose, std::span<const std::int32_t> cells) const;
  void MeasuredOutline(std::span<const std::int32_t> cells, const models::Pose2& X_WO, Scratch* scratch,
                       models::Footprint* footprint_O) const;

  models::HeightmapGrid grid_;
  InstanceFitConfig config_;
  std::vector<Template> templates_;
};

}  // namespace foresight::perception
