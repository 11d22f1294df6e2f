#include "foresight/sim_hil/dense_generator.hpp"

#include "foresight/models/random.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdio>
#include <optional>
#include <stdexcept>

namespace foresight::sim_hil {
namespace {

using models::Pose2;
using models::ShapeClass;
using models::Vec2;

constexpr double kCell_m = 0.045;  // the blocks' common width
constexpr double kQuarter = models::kPi / 2;
constexpr int kMaxAttempts = 200;

struct Item {
  ShapeClass shape;
  Pose2 X_PB;  // in the pack frame P
};

models::Footprint FootprintAt(ShapeClass shape, const Pose2& X) {
  return models::GetShape(shape).cross_section_B.Transformed(X);
}

// Draws an index from unnormalised weights.
template <std::size_t N>
int Draw(models::RandomStream& rng, const std::array<double, N>& weights) {
  double total = 0.0;
  for (double w : weights) total += w;
  double u = rng.Uniform() * total;
  for (std::size_t i = 0; i < N; ++i) {
    if ((u -= weights[i]) < 0.0) return static_cast<int>(i);
  }
  return static_cast<int>(N - 1);
}

double QuarterTurn(models::RandomStream& rng) { return kQuarter * static_cast<double>(rng.Below(4)); }
double HalfTurn(models::RandomStream& rng) { return models::kPi * static_cast<double>(rng.Below(2)); }

// ---- Cell layouts (grid and brick): a rows x cols lattice of 45 mm cells plus the gap. ----

enum class CellKind {
  kCube,
  kCylinder,
  kHalfCubePair,
  kHalfCylinderPair,
  kHalfCube,
  kEmpty,
  kRect,
  kConcave,
  kTriangle
};

bool TwoCells(CellKind k) { return k == CellKind::kRect || k == CellKind::kConcave || k == CellKind::kTriangle; }

struct Lattice {
  int rows = 0, cols = 0;
  double pitch_m = kCell_m;
  std::vector<std::uint8_t> used;

  bool Inside(int r, int c) const { return r >= 0 && r < rows && c >= 0 && c < cols; }
  bool Free(int r, int c) const { return Inside(r, c) && !used[static_cast<std::size_t>(r * cols + c)]; }
  void Use(int r, int c) { used[static_cast<std::size_t>(r * cols + c)] = 1; }
  Vec2 Center(int r, int c) const { return {(c - 0.5 * (cols - 1)) * pitch_m, (r - 0.5 * (rows - 1)) * pitch_m}; }
};

// The blocks of one cell item; a two-cell item spans (r, c) and (r + dr, c + dc).
void EmitCellItem(CellKind kind, const Lattice& grid, int r, int c, int dr, int dc, double gap_m,
                  models::RandomStream& rng, std::vector<Item>* out) {
  const Vec2 center =
      TwoCells(kind) ? Vec2(0.5 * (grid.Center(r, c) + grid.Center(r + dr, c + dc))) : grid.Center(r, c);
  const bool along_x = dc != 0;  // a two-cell item's long axis in the pack frame
  switch (kind) {
    case CellKind::kCube:
      out->push_back({ShapeClass::kCube, {center.x(), center.y(), QuarterTurn(rng)}});
      break;
    case CellKind::kCylinder:
      out->push_back({ShapeClass::kCylinder, {center.x(), center.y(), rng.Uniform(-models::kPi, models::kPi)}});
      break;
    case CellKind::kHalfCubePair: {
      // Two 22.5 x 45 halves side by side; the pair's split runs along x or y.
      const double yaw = kQuarter * static_cast<double>(rng.Below(2));
      const Vec2 across = Pose2{0, 0, yaw}.Rotate(Vec2(0.25 * kCell_m + 0.5 * gap_m, 0.0));
      out->push_back({ShapeClass::kHalfCube, {center.x() + across.x(), center.y() + across.y(), yaw + HalfTurn(rng)}});
      out->push_back({ShapeClass::kHalfCube, {center.x() - across.x(), center.y() - across.y(), yaw + HalfTurn(rng)}});
      break;
    }
    case CellKind::kHalfCylinderPair: {
      // Flat faces together: a 44 mm disc in two halves (the flat face is at local y = +11 mm).
      const double yaw = QuarterTurn(rng);
      const Vec2 shift = Pose2{0, 0, yaw}.Rotate(Vec2(0.0, -0.011 - 0.5 * gap_m));
      out->push_back({ShapeClass::kHalfCylinder, {center.x() + shift.x(), center.y() + shift.y(), yaw}});
      out->push_back({ShapeClass::kHalfCylinder, {center.x() - shift.x(), center.y() - shift.y(), yaw + models::kPi}});
      break;
    }
    case CellKind::kHalfCube: {
      const double yaw = QuarterTurn(rng);
      const Vec2 shift = Pose2{0, 0, yaw}.Rotate(Vec2(0.25 * kCell_m, 0.0));
      out->push_back({ShapeClass::kHalfCube, {center.x() + shift.x(), center.y() + shift.y(), yaw}});
      break;
    }
    case CellKind::kEmpty:
      break;
    case CellKind::kRect:  // long axis local y
      out->push_back({ShapeClass::kRect, {center.x(), center.y(), (along_x ? kQuarter : 0.0) + HalfTurn(rng)}});
      break;
    case CellKind::kConcave:  // long axis local x
      out->push_back({ShapeClass::kConcave, {center.x(), center.y(), (along_x ? 0.0 : kQuarter) + HalfTurn(rng)}});
      break;
    case CellKind::kTriangle:  // long axis local y
      out->push_back({ShapeClass::kTriangle, {center.x(), center.y(), (along_x ? kQuarter : 0.0) + HalfTurn(rng)}});
      break;
  }
}

// A free neighbour cell for a two-cell item at (r, c), as (dr, dc): along the rows only for a
// brick bond, else the first free one from a random side.
std::optional<std::array<int, 2>> FreeNeighbour(const Lattice& grid, int r, int c, bool brick,
                                                models::RandomStream& rng) {
  if (brick) return grid.Free(r, c + 1) ? std::optional<std::array<int, 2>>({0, 1}) : std::nullopt;
  static constexpr std::array<std::array<int, 2>, 4> kDirs = {{{0, 1}, {0, -1}, {1, 0}, {-1, 0}}};
  const int start = static_cast<int>(rng.Below(4));
  for (int k = 0; k < 4; ++k) {
    const auto& d = kDirs[static_cast<std::size_t>((start + k) % 4)];
    if (grid.Free(r + d[0], c + d[1])) return d;
  }
  return std::nullopt;
}

// Grid (mixed cells in random order) or brick (rows left to right, long blocks along the rows,
// odd rows offset by half a block).
std::vector<Item> CellPack(bool brick, double gap_m, models::RandomStream& rng) {
  Lattice grid;
  grid.rows = 4 + static_cast<int>(rng.Below(2));
  grid.cols = 4 + static_cast<int>(rng.Below(2));
  grid.pitch_m = kCell_m + gap_m;
  grid.used.assign(static_cast<std::size_t>(grid.rows * grid.cols), 0);
  std::vector<Item> items;

  // The target first, in an interior cell (both cells interior for a two-cell target), so that a
  // neighbour lies against each of its sides; of a pair, the target is the first half.
  static constexpr std::array<CellKind, 7> kTargetKinds = {
      CellKind::kCube,     CellKind::kRect,   CellKind::kCylinder, CellKind::kHalfCubePair, CellKind::kHalfCylinderPair,
      CellKind::kTriangle, CellKind::kConcave};
  const CellKind target = kTargetKinds[static_cast<std::size_t>(Draw(rng, std::array<double, 7>{4, 2, 1, 1, 1, 1, 1}))];
  const int tr = 1 + static_cast<int>(rng.Below(static_cast<std::uint64_t>(grid.rows - 2)));
  const int tc = 1 + static_cast<int>(rng.Below(static_cast<std::uint64_t>(grid.cols - 2)));
  int dr = 0, dc = 0;
  if (TwoCells(target)) {
    // The second cell: an interior neighbour (4 x 4 grids have a 2 x 2 interior, so one exists).
    const bool right = tc + 1 <= grid.cols - 2, left = tc - 1 >= 1;
    const bool down = tr + 1 <= grid.rows - 2, up = tr - 1 >= 1;
    if ((right || left) && (brick || !(down || up) || rng.Below(2) == 0)) {
      dc = right ? 1 : -1;
    } else {
      dr = down ? 1 : -1;
    }
    grid.Use(tr + dr, tc + dc);
  }
  grid.Use(tr, tc);
  EmitCellItem(target, grid, tr, tc, dr, dc, gap_m, rng, &items);

  // Then every other cell.
  std::vector<int> order(static_cast<std::size_t>(grid.rows * grid.cols));
  for (int i = 0; i < static_cast<int>(order.size()); ++i) order[static_cast<std::size_t>(i)] = i;
  if (!brick) {
    for (std::size_t i = order.size(); i > 1; --i) std::swap(order[i - 1], order[rng.Below(i)]);
  }
  static constexpr std::array<CellKind, 9> kKinds = {
      CellKind::kCube,  CellKind::kCylinder, CellKind::kHalfCubePair, CellKind::kHalfCylinderPair, CellKind::kHalfCube,
      CellKind::kEmpty, CellKind::kRect,     CellKind::kConcave,      CellKind::kTriangle};
  const std::array<double, 9> grid_weights = {30, 10, 15, 4, 4, 4, 22, 6, 5};
  const std::array<double, 9> brick_weights = {12, 3, 6, 1, 2, 2, 60, 8, 6};
  for (int cell : order) {
    const int r = cell / grid.cols, c = cell % grid.cols;
    if (!grid.Free(r, c)) continue;
    CellKind kind = kKinds[static_cast<std::size_t>(Draw(rng, brick ? brick_weights : grid_weights))];
    // Brick bond: an odd row starts with a one-cell block, so its joints fall mid-block.
    if (brick && r % 2 == 1 && c == 0 && TwoCells(kind)) kind = CellKind::kCube;
    int ndr = 0, ndc = 0;
    if (TwoCells(kind)) {
      if (const std::optional<std::array<int, 2>> d = FreeNeighbour(grid, r, c, brick, rng)) {
        ndr = (*d)[0], ndc = (*d)[1];
        grid.Use(r + ndr, c + ndc);
      } else {
        kind = CellKind::kCube;
      }
    }
    grid.Use(r, c);
    EmitCellItem(kind, grid, r, c, ndr, ndc, gap_m, rng, &items);
  }
  return items;
}

// ---- Irregular pack: blocks slid together around the target. ----

// Slides a block from `start` along `dir` until it would come within `gap_m` of a placed one;
// the last clear position (found in 2 mm steps, then by bisection to 10 um), or nullopt when it
// meets nothing within 0.3 m.
std::optional<Vec2> SlideIn(ShapeClass shape, double yaw, const Vec2& start, const Vec2& dir,
                            const std::vector<models::Footprint>& placed, double gap_m) {
  auto hits = [&](double s) {
    const Vec2 p = start + s * dir;
    const models::Footprint f = FootprintAt(shape, {p.x(), p.y(), yaw});
    for (const models::Footprint& g : placed) {
      if (models::FootprintOverlapDepth(f, g) > -gap_m) return true;
    }
    return false;
  };
  constexpr double kStep_m = 0.002;
  if (hits(0.0)) return std::nullopt;
  for (double s = kStep_m; s <= 0.3; s += kStep_m) {
    if (!hits(s)) continue;
    double clear = s - kStep_m, blocked = s;
    while (blocked - clear > 1e-5) {
      const double mid = 0.5 * (clear + blocked);
      (hits(mid) ? blocked : clear) = mid;
    }
    return start + clear * dir;
  }
  return std::nullopt;
}

ShapeClass DrawClutterShape(models::RandomStream& rng) {
  static constexpr std::array<ShapeClass, 7> kShapes = {
      ShapeClass::kCube,     ShapeClass::kRect,    ShapeClass::kHalfCube,    ShapeClass::kCylinder,
      ShapeClass::kTriangle, ShapeClass::kConcave, ShapeClass::kHalfCylinder};
  return kShapes[static_cast<std::size_t>(Draw(rng, std::array<double, 7>{5, 4, 2, 2, 1, 1, 1}))];
}

std::vector<Item> IrregularPack(int n_objects, double gap_m, models::RandomStream& rng) {
  std::vector<Item> items;
  std::vector<models::Footprint> placed;
  auto add = [&](ShapeClass shape, const Pose2& X) {
    items.push_back({shape, X});
    placed.push_back(FootprintAt(shape, X));
  };
  add(DrawClutterShape(rng), {0.0, 0.0, 0.0});
  // One neighbour against each of the target's four sides, slid in along the side's normal.
  const std::array<Vec2, 4> sides = {Vec2(1, 0), Vec2(-1, 0), Vec2(0, 1), Vec2(0, -1)};
  for (const Vec2& n : sides) {
    for (int attempt = 0; attempt < 20; ++attempt) {
      const ShapeClass shape = DrawClutterShape(rng);
      const double yaw = QuarterTurn(rng);
      const Vec2 lateral(-n.y(), n.x());
      const Vec2 start = 0.25 * n + rng.Uniform(-0.012, 0.012) * lateral;
      if (const std::optional<Vec2> p = SlideIn(shape, yaw, start, -n, placed, gap_m)) {
        add(shape, {p->x(), p->y(), yaw});
        break;
      }
    }
  }
  // The rest slid towards the target from random directions, so that the pack grows compact.
  for (int attempt = 0; static_cast<int>(items.size()) < n_objects && attempt < 200; ++attempt) {
    const ShapeClass shape = DrawClutterShape(rng);
    const double yaw = rng.Uniform(-models::kPi, models::kPi);
    const double phi = rng.Uniform(-models::kPi, models::kPi);
    const Vec2 d(std::cos(phi), std::sin(phi)), lateral(-d.y(), d.x());
    const std::optional<Vec2> p = SlideIn(shape, yaw, 0.28 * d + rng.Uniform(-0.02, 0.02) * lateral, -d, placed, gap_m);
    if (p && p->norm() < 0.13) add(shape, {p->x(), p->y(), yaw});
  }
  return items;
}

// The scene from pack-frame items: every block inside the workspace, none overlapping.
std::optional<Scenario> Place(const std::vector<Item>& items, const Pose2& X_WP, std::uint64_t seed,
                              models::RandomStream& rng) {
  const models::Workspace ws;
  Scenario s;
  char name[32];
  std::snprintf(name, sizeof name, "dense-%06llu", static_cast<unsigned long long>(seed));
  s.source = name;
  std::vector<models::Footprint> placed;
  for (const Item& item : items) {
    const Pose2 X_WB = X_WP.Compose(item.X_PB);
    const models::Footprint f = FootprintAt(item.shape, X_WB);
    for (const models::ConvexPolygon& part : f.parts()) {
      for (const Vec2& v : part.vertices()) {
        if (!ws.Contains(v)) return std::nullopt;
      }
    }
    for (const models::Footprint& g : placed) {
      if (models::FootprintOverlapDepth(f, g) > -1e-5) return std::nullopt;
    }
    placed.push_back(f);
    SceneObject o;
    o.shape = item.shape;
    const auto& c = kPublishedClutterRgb255[rng.Below(kPublishedClutterRgb255.size())];
    o.rgb = s.objects.empty() ? kTargetRgb : Eigen::Vector3d(c[0], c[1], c[2]) / 255.0;
    o.p_W = {X_WB.x_m, X_WB.y_m, 0.5 * models::GetShape(item.shape).height_m};
    o.rpy_rad = {0.0, 0.0, X_WB.yaw_rad};
    o.line = static_cast<int>(s.objects.size()) + 1;
    s.objects.push_back(o);
  }
  return s;
}

}  // namespace

std::string_view DenseLayoutName(DenseLayout layout) {
  switch (layout) {
    case DenseLayout::kGrid:
      return "grid";
    case DenseLayout::kBrick:
      return "brick";
    case DenseLayout::kIrregular:
      return "irregular";
  }
  return "?";
}

DenseLayout DenseLayoutOf(std::uint64_t seed) { return static_cast<DenseLayout>(seed % 3); }

int EnclosedSides(const Scenario& scenario, double within_m) {
  if (scenario.objects.empty()) return 0;
  const SceneObject& t = scenario.objects.front();
  const Pose2 X_WT{t.p_W.x(), t.p_W.y(), t.rpy_rad.z()};
  int sides = 0;
  for (const Vec2& n_T : {Vec2(1, 0), Vec2(-1, 0), Vec2(0, 1), Vec2(0, -1)}) {
    const Vec2 shift = X_WT.Rotate(within_m * n_T);
    const models::Footprint moved = FootprintAt(t.shape, {X_WT.x_m + shift.x(), X_WT.y_m + shift.y(), X_WT.yaw_rad});
    bool enclosed = false;
    for (std::size_t i = 1; i < scenario.objects.size() && !enclosed; ++i) {
      const SceneObject& o = scenario.objects[i];
      enclosed =
          models::FootprintOverlapDepth(moved, FootprintAt(o.shape, {o.p_W.x(), o.p_W.y(), o.rpy_rad.z()})) > 0.0;
    }
    sides += enclosed ? 1 : 0;
  }
  return sides;
}

Scenario GenerateDensePack(std::uint64_t seed, const DenseGeneratorConfig& config) {
  const DenseLayout layout = DenseLayoutOf(seed);
  const models::Workspace ws;
  // Attempts are independent streams of the seed, so a rejected draw changes nothing after it.
  for (int attempt = 0; attempt < kMaxAttempts; ++attempt) {
    models::RandomStream rng(models::HashKeys(seed, 0xde45e, static_cast<std::uint64_t>(attempt)));
    const double gap_m = rng.Uniform(config.min_gap_m, config.max_gap_m);
    const int n_wanted =
        config.min_objects +
        static_cast<int>(rng.Below(static_cast<std::uint64_t>(config.max_objects - config.min_objects + 1)));
    const std::vector<Item> items = layout == DenseLayout::kIrregular
                                        ? IrregularPack(n_wanted, gap_m, rng)
                                        : CellPack(layout == DenseLayout::kBrick, gap_m, rng);
    const int n = static_cast<int>(items.size());
    if (n < config.min_objects || n > config.max_objects) continue;
    const Pose2 X_WP{ws.Center().x() + rng.Uniform(-0.02, 0.02), ws.Center().y() + rng.Uniform(-0.02, 0.02),
                     rng.Uniform(-models::kPi, models::kPi)};
    std::optional<Scenario> scene = Place(items, X_WP, seed, rng);
    if (scene && EnclosedSides(*scene, config.enclosed_within_m) == 4) return *std::move(scene);
  }
  throw std::logic_error("dense generator: no valid pack for seed " + std::to_string(seed) + " in " +
                         std::to_string(kMaxAttempts) + " attempts");
}

}  // namespace foresight::sim_hil
