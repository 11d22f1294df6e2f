#include "foresight/perception/composite.hpp"

#include <algorithm>
#include <array>
#include <cmath>

namespace foresight::perception {
namespace {

// One seam of a composite in the whole's body frame: through `point_B` along `along_B`, of
// half-length half_length_m; its control lines lie control_offset_m to either side.
struct SeamTemplate {
  models::ShapeClass whole, part;
  models::Vec2 point_B, along_B;
  double half_length_m, control_offset_m;
};

constexpr double kEndMargin_m = 0.003;  // the seam's ends touch the outline: left out

const std::array<SeamTemplate, 3> kSeams = {{
    // Two cubes end to end along the rect's long side (body y).
    {models::ShapeClass::kRect, models::ShapeClass::kCube, {0.0, 0.0}, {1.0, 0.0}, 0.0225, 0.0225},
    // Two half-cubes side by side, split either way.
    {models::ShapeClass::kCube, models::ShapeClass::kHalfCube, {0.0, 0.0}, {0.0, 1.0}, 0.0225, 0.01125},
    {models::ShapeClass::kCube, models::ShapeClass::kHalfCube, {0.0, 0.0}, {1.0, 0.0}, 0.0225, 0.01125},
}};

// Share of positions (every half cell) along a world segment with a gap cell within a cell of it.
double LineEvidence(const models::Vec2& centre_W, const models::Vec2& along_W, double half_length_m,
                    const models::HeightmapGrid& grid, const std::uint8_t* gap) {
  const models::Vec2 across_W(-along_W.y(), along_W.x());
  const double step = 0.5 * grid.resolution_m;
  int positions = 0, hits = 0;
  for (double t = -half_length_m; t <= half_length_m; t += step) {
    bool hit = false;
    for (const double s : {-0.75 * grid.resolution_m, 0.0, 0.75 * grid.resolution_m}) {
      const models::Vec2 p = centre_W + t * along_W + s * across_W;
      const auto r = static_cast<int>(std::lround((p.x() - grid.workspace.x_min_m) / grid.resolution_m));
      const auto c = static_cast<int>(std::lround((p.y() - grid.workspace.y_min_m) / grid.resolution_m));
      if (r >= 0 && c >= 0 && r < grid.rows && c < grid.cols) hit = hit || gap[r * grid.cols + c] == 1;
    }
    ++positions;
    hits += hit ? 1 : 0;
  }
  return positions > 0 ? static_cast<double>(hits) / positions : 0.0;
}

}  // namespace

CompositeSeam BestCompositeSeam(models::ShapeClass whole, const models::Pose2& X_WO, const models::HeightmapGrid& grid,
                                const std::uint8_t* gap) {
  CompositeSeam best;
  for (const SeamTemplate& seam : kSeams) {
    if (seam.whole != whole) continue;
    const models::Vec2 point_W = X_WO.Apply(seam.point_B), along_W = X_WO.Rotate(seam.along_B);
    const models::Vec2 normal_W(-along_W.y(), along_W.x());
    const double half = seam.half_length_m - kEndMargin_m;
    CompositeSeam reading{whole, seam.part, point_W, normal_W, LineEvidence(point_W, along_W, half, grid, gap), 0.0};
    for (const double side : {-1.0, 1.0}) {
      const models::Vec2 middle_W = point_W + side * seam.control_offset_m * normal_W;
      reading.control = std::max(reading.control, LineEvidence(middle_W, along_W, half, grid, gap));
    }
    if (best.whole == models::ShapeClass::kUnknown ||
        reading.evidence - reading.control > best.evidence - best.control) {
      best = reading;
    }
  }
  return best;
}

}  // namespace foresight::perception
