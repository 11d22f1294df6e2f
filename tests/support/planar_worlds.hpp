// Test support: small planar worlds of upright built-in shapes, written as a list of poses.
#pragma once

#include "foresight/models/world_state.hpp"

#include <initializer_list>

namespace foresight::testing {

struct PlacedShape {
  models::ShapeClass shape;
  double x, y, yaw;  // world frame, metres and radians
};

// Upright objects in list order (the first is the target, as MakeObjectModel leaves it).
inline models::PlanarWorld MakeWorld(std::initializer_list<PlacedShape> objects) {
  models::PlanarWorld w;
  for (const PlacedShape& p : objects) {
    w.scene.objects.push_back(models::MakeObjectModel(p.shape, Eigen::Matrix3d::Identity(), nullptr));
    w.state.pose(w.state.num_objects++) = {p.x, p.y, p.yaw};
  }
  return w;
}

}  // namespace foresight::testing
