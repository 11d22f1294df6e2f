#include "foresight/sim_hil/scene_generator.hpp"

#include "foresight/models/random.hpp"
#include "foresight/models/world_state.hpp"

#include <array>
#include <cmath>

namespace foresight::sim_hil {
namespace {

// Colours of the published scenes' non-target blocks.
const std::array<Eigen::Vector3d, 6> kPalette = {
    Eigen::Vector3d(0.349, 0.631, 0.310), Eigen::Vector3d(0.612, 0.459, 0.373), Eigen::Vector3d(0.949, 0.557, 0.169),
    Eigen::Vector3d(0.929, 0.788, 0.282), Eigen::Vector3d(1.0, 0.341, 0.349),   Eigen::Vector3d(0.729, 0.690, 0.675)};

// Shapes drawn for clutter, weighted like the published scenes (few half-cylinders).
models::ShapeClass DrawShape(models::RandomStream& rng) {
  static constexpr std::array<models::ShapeClass, 10> kBag = {
      models::ShapeClass::kCube,        models::ShapeClass::kCube,     models::ShapeClass::kRect,
      models::ShapeClass::kRect,        models::ShapeClass::kHalfCube, models::ShapeClass::kHalfCube,
      models::ShapeClass::kCylinder,    models::ShapeClass::kTriangle, models::ShapeClass::kConcave,
      models::ShapeClass::kHalfCylinder};
  return kBag[rng.Below(kBag.size())];
}

}  // namespace

Scenario GeneratePackedScene(std::uint64_t seed, const SceneGeneratorConfig& config) {
  models::RandomStream rng(models::HashKeys(seed, 0x5ce7e));
  const int n = config.min_objects +
                static_cast<int>(rng.Below(static_cast<std::uint64_t>(config.max_objects - config.min_objects) + 1));
  Scenario scenario;
  scenario.source = "generated(seed=" + std::to_string(seed) + ")";
  const models::Workspace ws;
  std::vector<models::Footprint> placed;  // world footprints so far
  std::vector<Eigen::Vector2d> centers;

  auto overlaps = [&](const models::Footprint& f) {
    for (const models::Footprint& g : placed) {
      if (models::FootprintOverlapDepth(f, g) > -config.gap_m * 0.5) return true;
    }
    return false;
  };
  for (int attempt = 0; static_cast<int>(scenario.objects.size()) < n && attempt < 400; ++attempt) {
    const bool first = scenario.objects.empty();
    const models::ShapeClass shape = DrawShape(rng);
    const models::ShapeDef& def = models::GetShape(shape);
    const double yaw = rng.Uniform(-models::kPi, models::kPi);
    models::Vec2 p = ws.Center() + models::Vec2(rng.Uniform(-0.02, 0.02), rng.Uniform(-0.02, 0.02));
    if (!first) {
      // Slide in from far away along a random direction towards a placed object until touching.
      const std::size_t anchor = static_cast<std::size_t>(rng.Below(placed.size()));
      const double dir = rng.Uniform(-models::kPi, models::kPi);
      const models::Vec2 d(std::cos(dir), std::sin(dir));
      bool found = false;
      for (int r_mm = 200; r_mm > 0; --r_mm) {
        const double r = 0.001 * r_mm;
        const models::Vec2 q = centers[anchor] + r * d;
        if (overlaps(def.cross_section_B.Transformed({q.x(), q.y(), yaw}))) {
          p = centers[anchor] + (r + 0.001 + config.gap_m) * d;
          found = true;
          break;
        }
      }
      if (!found) continue;
    }
    const models::Footprint f = def.cross_section_B.Transformed({p.x(), p.y(), yaw});
    if (!first && overlaps(f)) continue;
    if ((p - ws.Center()).norm() > config.placement_radius_m || !ws.Contains(p)) continue;
    SceneObject o;
    o.shape = shape;
    o.rgb = first ? kTargetRgb : kPalette[scenario.objects.size() % kPalette.size()];
    o.p_W = {p.x(), p.y(), 0.5 * def.height_m + 0.001};
    o.rpy_rad = {0.0, 0.0, yaw};
    o.line = static_cast<int>(scenario.objects.size()) + 1;
    scenario.objects.push_back(o);
    placed.push_back(f);
    centers.push_back(p);
  }
  return scenario;
}

}  // namespace foresight::sim_hil
