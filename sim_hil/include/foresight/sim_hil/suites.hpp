// Named scene suites: the shipped files (sim_hil/scenarios/, see SOURCES.md there) and the dense
// packs generated from seeds, each with its role in the evaluation and the collision margin it is
// run at by default (docs/benchmark-protocol.md).
#pragma once

#include "foresight/sim_hil/scenario.hpp"

#include <filesystem>
#include <string_view>
#include <vector>

namespace foresight::sim_hil {

// The folder holding the shipped scenarios, found on the data search path (models/data_files.hpp);
// throws std::runtime_error naming the places tried when there is none.
std::filesystem::path ScenarioRoot();

// Scene files of a file suite, sorted by name: "vft-simple" (10), "vft-hard" (22),
// "pmbs-random-hard" (100), or any folder of .txt scene files. Throws std::runtime_error naming
// the suite when it is unknown, generated (see LoadSuite) or holds no scene.
std::vector<std::filesystem::path> SuiteFiles(std::string_view suite);

// The seeds of a generated suite: "dense-dev" (seeds 0-29) and "dense-report" (seeds
// 10000-10009); empty for any other name.
std::vector<std::uint64_t> GeneratedSuiteSeeds(std::string_view suite);

// Every scene of a suite, file or generated, in order. Throws ScenarioError for a bad file and
// std::runtime_error for an unknown suite.
std::vector<Scenario> LoadSuite(std::string_view suite);

// Development suites may be tuned on; report suites are measured with settings fixed beforehand.
enum class SuiteRole : std::uint8_t { kDevelopment, kReport, kOther };
SuiteRole RoleOf(std::string_view suite);
std::string_view SuiteRoleName(SuiteRole role);  // "development", "report", "other"

// The collision margin a suite is run at unless asked otherwise: 1 mm for the published VFT
// scenes (settled in PyBullet with its 1 mm hull margin, so their blocks touch only with it),
// 0 for every other suite (the PMBS scenes were placed touching at true dimensions).
double DefaultCollisionMargin_m(std::string_view suite);
// The same for one scene file: 1 mm when it lies in a shipped VFT folder.
double DefaultCollisionMarginForFile_m(const std::filesystem::path& scene_file);

}  // namespace foresight::sim_hil
