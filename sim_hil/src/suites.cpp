#include "foresight/sim_hil/suites.hpp"

#include <algorithm>
#include <cstdlib>
#include <stdexcept>
#include <string>

namespace foresight::sim_hil {

std::filesystem::path ScenarioRoot() {
  if (const char* env = std::getenv("FORESIGHT_SCENARIOS"); env != nullptr && *env != '\0') return env;
  return FORESIGHT_SCENARIO_DIR;
}

std::vector<std::filesystem::path> SuiteFiles(std::string_view suite) {
  std::filesystem::path dir;
  if (suite == "vft-simple") {
    dir = ScenarioRoot() / "vft" / "simple";
  } else if (suite == "vft-hard") {
    dir = ScenarioRoot() / "vft" / "hard";
  } else if (suite == "pmbs-random-hard") {
    dir = ScenarioRoot() / "pmbs" / "random-hard";
  } else {
    dir = std::filesystem::path(suite);
    if (!std::filesystem::is_directory(dir)) {
      throw std::runtime_error("suite '" + std::string(suite) +
                               "': not a known suite (vft-simple, vft-hard, pmbs-random-hard) nor a folder");
    }
  }
  std::vector<std::filesystem::path> files;
  std::error_code ec;
  for (const auto& entry : std::filesystem::directory_iterator(dir, ec)) {
    if (entry.is_regular_file() && entry.path().extension() == ".txt") files.push_back(entry.path());
  }
  if (ec) throw std::runtime_error("suite '" + std::string(suite) + "': cannot read " + dir.string() + ": " + ec.message());
  if (files.empty()) throw std::runtime_error("suite '" + std::string(suite) + "': no .txt scene files in " + dir.string());
  std::sort(files.begin(), files.end());
  return files;
}

}  // namespace foresight::sim_hil
