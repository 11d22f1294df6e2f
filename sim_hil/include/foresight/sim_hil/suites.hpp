// Named scene suites shipped with the project (sim_hil/scenarios/, see SOURCES.md there).
#pragma once

#include <filesystem>
#include <string_view>
#include <vector>

namespace foresight::sim_hil {

// The folder holding the shipped scenarios: $FORESIGHT_SCENARIOS if set, else the source tree's
// sim_hil/scenarios (compiled in).
std::filesystem::path ScenarioRoot();

// Scene files of a suite, sorted by name: "vft-simple" (10), "vft-hard" (22),
// "pmbs-random-hard" (100), or any folder of .txt scene files. Throws std::runtime_error naming
// the suite when it is unknown or holds no scene.
std::vector<std::filesystem::path> SuiteFiles(std::string_view suite);

}  // namespace foresight::sim_hil
