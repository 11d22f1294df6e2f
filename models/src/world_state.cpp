#include "foresight/models/world_state.hpp"

#include <cmath>

namespace foresight::models {

ObjectModel MakeObjectModel(ShapeClass shape_class, const Eigen::Matrix3d& R_WB, double* yaw_rad) {
  const ShapeDef& def = GetShape(shape_class);
  const YawTilt split = SplitYaw(R_WB);
  ObjectModel m;
  m.shape_class = shape_class;
  m.footprint_B = ProjectedFootprint(def.cross_section_B, def.height_m, split.R_tilt);
  // Height of the top above the bottom: the prism's vertical extent after the tilt.
  const PrismVertices prism = MakePrismVertices(def.cross_section_B, def.height_m);
  double z_min = 1e9, z_max = -1e9;
  for (int i = 0; i < prism.offsets[static_cast<std::size_t>(prism.num_parts)]; ++i) {
    const double z = (split.R_tilt * prism.p_B[static_cast<std::size_t>(i)]).z();
    z_min = std::min(z_min, z);
    z_max = std::max(z_max, z);
  }
  m.height_m = z_max - z_min;
  const double up = split.R_tilt(2, 2);
  m.tilted = std::abs(up) < std::cos(10.0 * kPi / 180.0);
  // A tilted body's footprint has the symmetry of its projection; keep it only when upright.
  m.symmetry_order = m.tilted ? 1 : def.symmetry_order;
  if (m.tilted && shape_class == ShapeClass::kCylinder) m.symmetry_order = 2;
  m.bounding_radius_m = m.footprint_B.BoundingRadius();
  if (yaw_rad != nullptr) *yaw_rad = split.yaw_rad;
  return m;
}

ObjectModel MakeUnknownObjectModel(const Footprint& footprint_B, double height_m) {
  ObjectModel m;
  m.shape_class = ShapeClass::kUnknown;
  m.footprint_B = footprint_B;
  m.height_m = height_m;
  m.symmetry_order = 1;
  m.bounding_radius_m = footprint_B.BoundingRadius();
  return m;
}

ObjectModel WithCollisionMargin(ObjectModel model, double margin_m) {
  if (margin_m == 0.0) return model;
  model.footprint_B = model.footprint_B.Offset(margin_m);
  model.height_m += 2.0 * margin_m;
  model.bounding_radius_m = model.footprint_B.BoundingRadius();
  return model;
}

}  // namespace foresight::models
