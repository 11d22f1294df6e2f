// The planar world the planner reasons about. Split like MuJoCo's model/data: a PlanarScene holds
// what stays fixed during a decision (each object's footprint, height, class; the workspace), a
// PlanarState holds what a push changes (SE(2) poses, flags). A state is a small fixed-size value,
// so a rollout or a reset is a struct copy. Objects are indexed 0..n-1 in both; nothing here
// assumes the published shapes except ShapeClass (kUnknown objects are just polygons).
#pragma once

#include "foresight/models/geometry.hpp"
#include "foresight/models/shapes.hpp"
#include "foresight/models/workspace.hpp"

#include <array>
#include <cstdint>
#include <vector>

namespace foresight::models {

inline constexpr int kMaxObjects = 32;

struct ObjectModel {
  ShapeClass shape_class = ShapeClass::kUnknown;
  Footprint footprint_B;    // on the table, in the object's planar frame
  double height_m = 0.045;  // top above the table
  int symmetry_order = 1;   // of the footprint: n-fold, 0 continuous
  double bounding_radius_m = 0.0;
  // -1, or the object this one rests on (it moves with its support and is never pushed alone).
  int resting_on = -1;
  // The footprint is a projection of a tilted body (e.g. a cylinder on its side): such objects
  // may roll or tip, which the planar model knows it models poorly.
  bool tilted = false;
};

// Builds an ObjectModel for a body of a known shape with orientation R_WB (world frame).
// Returns the planar yaw through *yaw_rad.
ObjectModel MakeObjectModel(ShapeClass shape_class, const Eigen::Matrix3d& R_WB, double* yaw_rad);
// An object known only by its measured outline (perception): its own polygon parts.
ObjectModel MakeUnknownObjectModel(const Footprint& footprint_B, double height_m);
// The object as it collides in a world whose bodies carry a collision margin of margin_m (the
// published PyBullet scenes: 1 mm): footprint offset outward by the margin, height grown by twice
// the margin (a 45 mm cube collides as a 47 mm one). margin_m = 0 returns the model unchanged.
ObjectModel WithCollisionMargin(ObjectModel model, double margin_m);

struct PlanarScene {
  std::vector<ObjectModel> objects;  // allocated at configure time, read-only during a search
  int target = 0;
  Workspace workspace{};
};

// Per-object flags in a state.
enum ObjectFlag : std::uint8_t {
  kOutOfWorkspace = 1 << 0,  // the centre left the workspace
  kRemoved = 1 << 1,         // no longer on the table (a retrieved target)
};

struct PlanarState {
  std::array<Pose2, kMaxObjects> poses{};
  std::array<std::uint8_t, kMaxObjects> flags{};
  int num_objects = 0;

  const Pose2& pose(int i) const { return poses[static_cast<std::size_t>(i)]; }
  Pose2& pose(int i) { return poses[static_cast<std::size_t>(i)]; }
};

// A whole planar world: what an observation source (ground truth, perception) delivers.
struct PlanarWorld {
  PlanarScene scene;
  PlanarState state;
};

// An object's footprint placed in the world.
inline Footprint WorldFootprint(const PlanarScene& scene, const PlanarState& state, int i) {
  return scene.objects[static_cast<std::size_t>(i)].footprint_B.Transformed(state.pose(i));
}

}  // namespace foresight::models
