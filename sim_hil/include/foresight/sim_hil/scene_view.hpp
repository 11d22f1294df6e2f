// What the reference world looks like: bodies to render for a scene at given poses.
#pragma once

#include "foresight/sim_hil/reference_world.hpp"
#include "foresight/sim_hil/rgbd_camera.hpp"

#include <span>
#include <vector>

namespace foresight::sim_hil {

// Bodies to render for a scene at the given poses (removed objects skipped), plus finger pads;
// with `meshes`, each object is drawn as its shape's mesh (which must outlive the bodies).
std::vector<RenderBody> RenderBodies(const Scenario& scenario, const std::vector<ObjectPose>& poses,
                                     const std::vector<std::uint8_t>& removed = {}, std::span<const PadPose> pads = {},
                                     const BlockMeshes* meshes = nullptr);

// The world as it stands now.
std::vector<RenderBody> RenderBodies(const ReferenceWorld& world, const BlockMeshes* meshes = nullptr);

}  // namespace foresight::sim_hil
