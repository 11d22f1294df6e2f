// How deeply two scene objects interpenetrate, from their shapes' prisms at their scene poses
// (internal to sim_hil: the scene parser refuses scenes that cannot be).
#pragma once

#include "foresight/sim_hil/scenario.hpp"

namespace foresight::sim_hil {

// The depth (m) by which two objects' bodies interpenetrate: the largest, over their convex
// prism parts, of the minimum translation that separates two parts (separating-axis test in
// 3-D, so tilted and stacked bodies are judged by their real extent). <= 0 when apart.
double InterpenetrationDepth_m(const SceneObject& a, const SceneObject& b);

}  // namespace foresight::sim_hil
