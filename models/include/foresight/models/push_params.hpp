// Physical parameters of the planar push model, fitted to the reference world by
// `foresight calibrate` and loaded from a YAML file (config/push_params.yaml is that program's
// output). Read-only while the model runs.
#pragma once

#include "foresight/models/geometry.hpp"
#include "foresight/models/shapes.hpp"

#include <array>
#include <filesystem>
#include <stdexcept>
#include <string>

namespace foresight::models {

// Table friction of one object class, as an ellipsoidal limit surface about the centre of
// pressure: f_max = weight * mu * m * g (only ratios between objects matter), tau_max = f_max * c.
struct ShapeFriction {
  double torsion_radius_m = 0.03;    // c
  Vec2 cop_offset_m = Vec2::Zero();  // centre of pressure from the footprint centroid, body frame
  double friction_weight = 1.0;      // relative mu * m
};

struct PushParams {
  std::array<ShapeFriction, kNumBuiltinShapes> shapes{};
  // Objects of unknown shape: c = factor * the uniform-pressure radius of gyration of the polygon.
  double unknown_torsion_factor = 1.6;
  double pusher_object_friction = 0.5;
  double object_object_friction = 0.25;
  // After the pusher stops, moving objects slide on by this distance along their last motion.
  double post_push_slide_m = 0.0005;
  // The pusher footprint grows by this much on every side (contact margins in the reference world).
  double pusher_inflation_m = 0.0;

  const ShapeFriction& For(ShapeClass c) const { return shapes[static_cast<std::size_t>(c)]; }
  ShapeFriction& For(ShapeClass c) { return shapes[static_cast<std::size_t>(c)]; }
};

// Defaults before calibration: c = half-diagonal of the bounding box (Bullet supports a box on its
// four corners), no centre-of-pressure offset, the published frictions.
PushParams DefaultPushParams();

// Bad parameter file: what() names the file and the key, e.g.
// "p.yaml: shapes.cube.torsion_radius_m: must be a positive number (got -1)".
class ParamsError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

// Loads every key (all are required; unknown shape names are errors).
PushParams LoadPushParams(const std::filesystem::path& path);
PushParams ParsePushParams(const std::string& yaml_text, const std::string& source);
// Writes the parameters with a header comment (e.g. the command that produced them).
std::string FormatPushParams(const PushParams& params, const std::string& header_comment);

}  // namespace foresight::models
