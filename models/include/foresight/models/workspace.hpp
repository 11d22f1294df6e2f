// The published workspace and its top-down grid (docs/published-setup.md, frame and setup). World
// frame W: robot base at the origin, z up, metres; the table top is z = 0.
#pragma once

#include "foresight/models/geometry.hpp"

namespace foresight::models {

struct Workspace {
  double x_min_m = 0.276;
  double x_max_m = 0.724;
  double y_min_m = -0.224;
  double y_max_m = 0.224;

  bool Contains(const Vec2& p_W) const {
    return p_W.x() >= x_min_m && p_W.x() <= x_max_m && p_W.y() >= y_min_m && p_W.y() <= y_max_m;
  }
  Vec2 Center() const { return {0.5 * (x_min_m + x_max_m), 0.5 * (y_min_m + y_max_m)}; }
};

// Top-down grid over the workspace: row along x, column along y,
// x = x_min + resolution * row, y = y_min + resolution * col (the published mapping).
struct HeightmapGrid {
  Workspace workspace{};
  double resolution_m = 0.002;
  int rows = 224;
  int cols = 224;

  Vec2 CellToWorld(int row, int col) const {
    return {workspace.x_min_m + resolution_m * row, workspace.y_min_m + resolution_m * col};
  }
};

}  // namespace foresight::models
