// Composite readings: two flush objects of one colour and height can fit one library shape —
// two cubes end to end fit the rect, two half-cubes side by side fit the cube. Such a composite
// has a seam the single object has not; the seam is looked for in the cells' gap evidence
// (SegmentationScratch::gap: a point far below or much darker than the top, or none) along it,
// against parallel lines through the middles of the parts, where a single object and a composite
// look alike. Run time: no allocation, no throw.
#pragma once

#include <cstdint>

#include "foresight/models/geometry.hpp"
#include "foresight/models/shapes.hpp"
#include "foresight/models/workspace.hpp"

namespace foresight::perception {

struct CompositeConfig {
  // A seam reads as seen when at least this share of the positions along it show a gap within a
  // cell of the line, and that share exceeds the control lines' by min_seam_margin.
  double min_seam_evidence = 0.3;
  double min_seam_margin = 0.2;
};

// The seam of a composite reading of one library fit, in the world.
struct CompositeSeam {
  models::ShapeClass whole = models::ShapeClass::kUnknown;  // the fitted class
  models::ShapeClass part = models::ShapeClass::kUnknown;   // the class of each of the two parts
  models::Vec2 point_W = models::Vec2::Zero();              // a point on the seam
  models::Vec2 normal_W = models::Vec2::UnitX();            // across it, towards the second part
  double evidence = 0.0;                                    // share of positions along the seam that show a gap
  double control = 0.0;  // the same along the parts' middle lines (the larger of the two)
};

// The composite seam of a fit of class `whole` at X_WO with the most evidence; whole = kUnknown
// when the class has no composite reading (only the rect and the cube have). `gap` is per grid
// cell, row-major; a cell counts when its value is 1.
CompositeSeam BestCompositeSeam(models::ShapeClass whole, const models::Pose2& X_WO, const models::HeightmapGrid& grid,
                                const std::uint8_t* gap);

}  // namespace foresight::perception
