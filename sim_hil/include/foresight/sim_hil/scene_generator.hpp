// Seeded random packed scenes, like the published random-hard ones: the blue target near the
// workspace centre with other blocks packed tightly around it. For development and validation
// sets, so that nothing is tuned to the 32 published scenes alone.
#pragma once

#include "foresight/sim_hil/scenario.hpp"

#include <cstdint>

namespace foresight::sim_hil {

struct SceneGeneratorConfig {
  int min_objects = 4;
  int max_objects = 15;
  double gap_m = 0.001;              // spacing between neighbours when placed
  double placement_radius_m = 0.12;  // objects stay within this of the target
};

// The same seed always gives the same scene. Objects are placed one by one, each against an
// already placed one from a random direction, without overlapping any.
Scenario GeneratePackedScene(std::uint64_t seed, const SceneGeneratorConfig& config = {});

}  // namespace foresight::sim_hil
