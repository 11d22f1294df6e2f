// Writes what the reference world looks like at one moment: camera colour and depth, the oracle
// heightmap and the object poses, into one folder.
#pragma once

#include "foresight/sim_hil/reference_world.hpp"
#include "foresight/sim_hil/rgbd_camera.hpp"

#include <nlohmann/json.hpp>

#include <filesystem>
#include <string>

namespace foresight::apps {

// Poses as JSON: {"objects": [{"index", "shape", "target", "removed", "x", "y", "z", "yaw",
// "roll", "pitch"}]}; metres and radians in the world frame.
nlohmann::json PosesJson(const sim_hil::ReferenceWorld& world);

// Writes rgb.png, depth.png (false colour), depth_z16.png (raw uint16, depth_unit_m units),
// heightmap.png, camera.json and poses.json into `dir` (created).
void WriteSnapshot(const std::filesystem::path& dir, const sim_hil::ReferenceWorld& world,
                   sim_hil::SceneRenderer& renderer, const std::string& stage);

}  // namespace foresight::apps
