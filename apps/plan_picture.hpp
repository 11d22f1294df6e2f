// Pictures of plans: the top-down view of a scene with pushes drawn as arrows and a grasp as the
// open finger pair; and a horizontal strip of such frames (the storyboard).
#pragma once

#include "foresight/anytime_mcts/planner.hpp"
#include "foresight/sim_hil/reference_world.hpp"

#include <opencv2/core.hpp>

#include <string>
#include <vector>

namespace foresight::apps {

// Top-down colour view of the world (3 px per 2 mm cell) with the plan drawn on it and a caption.
cv::Mat DrawPlan(const sim_hil::ReferenceWorld& world, const anytime_mcts::Plan* plan, const std::string& caption);
// The same view of given bodies (e.g. the lifted target between the pads).
cv::Mat DrawBodies(const sim_hil::ReferenceWorld& world, const std::vector<sim_hil::ObjectPose>& poses,
                   const std::vector<sim_hil::PadPose>& pads, const std::string& caption);
// Frames side by side (all the same size).
cv::Mat Strip(const std::vector<cv::Mat>& frames);

}  // namespace foresight::apps
