// Pictures of an observation, for people (CLI output, debugging). These allocate; not for the
// per-frame path.
#pragma once

#include <opencv2/core.hpp>

#include "foresight/perception/pipeline.hpp"

namespace foresight::perception {

// The frame's colour image (or, without one, its depth in grey) with every object's footprint
// outline projected at its top, its frame axes and "<track id> <class>"; the target is drawn
// thick in white with "TARGET". Status and target status are written in the top-left corner.
// Returns CV_8UC3 in R, G, B order.
cv::Mat DrawObservation(const RgbdInput& input, const Observation& observation);

// The top-down colour map of the last frame perceived with `context`, each instance's cells
// tinted by a colour of its own and unobserved cells black (CV_8UC3, R, G, B; one pixel a cell).
cv::Mat DrawInstances(const PerceptionContext& context);

}  // namespace foresight::perception
