#include "foresight/sim_hil/suites.hpp"

#include "foresight/models/data_files.hpp"
#include "foresight/sim_hil/dense_generator.hpp"

#include <algorithm>
#include <cstdlib>
#include <stdexcept>
#include <string>

namespace foresight::sim_hil {
namespace {

constexpr double kPublishedMargin_m = 0.001;
constexpr int kDevSuiteScenes = 30, kReportSuiteScenes = 10;
constexpr std::uint64_t kFirstReportSeed = 10000;

bool IsVft(std::string_view suite) { return suite == "vft-simple" || suite == "vft-hard"; }

}  // namespace

std::filesystem::path ScenarioRoot() { return models::FindDataRoot().scenario_dir; }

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
    if (!GeneratedSuiteSeeds(suite).empty()) {
      throw std::runtime_error("suite '" + std::string(suite) + "': a generated suite, it has no files");
    }
    if (!std::filesystem::is_directory(dir)) {
      throw std::runtime_error("suite '" + std::string(suite) +
                               "': not a known suite (vft-simple, vft-hard, pmbs-random-hard, dense-dev, dense-report) "
                               "nor a folder");
    }
  }
  std::vector<std::filesystem::path> files;
  std::error_code ec;
  for (const auto& entry : std::filesystem::directory_iterator(dir, ec)) {
    if (entry.is_regular_file() && entry.path().extension() == ".txt") files.push_back(entry.path());
  }
  if (ec)
    throw std::runtime_error("suite '" + std::string(suite) + "': cannot read " + dir.string() + ": " + ec.message());
  if (files.empty())
    throw std::runtime_error("suite '" + std::string(suite) + "': no .txt scene files in " + dir.string());
  std::sort(files.begin(), files.end());
  return files;
}

std::vector<std::uint64_t> GeneratedSuiteSeeds(std::string_view suite) {
  std::uint64_t first = 0;
  int count = 0;
  if (suite == "dense-dev") {
    first = 0, count = kDevSuiteScenes;
  } else if (suite == "dense-report") {
    first = kFirstReportSeed, count = kReportSuiteScenes;
  } else {
    return {};
  }
  std::vector<std::uint64_t> seeds;
  seeds.reserve(static_cast<std::size_t>(count));
  for (int i = 0; i < count; ++i) seeds.push_back(first + static_cast<std::uint64_t>(i));
  return seeds;
}

std::vector<Scenario> LoadSuite(std::string_view suite) {
  std::vector<Scenario> scenes;
  const std::vector<std::uint64_t> seeds = GeneratedSuiteSeeds(suite);
  scenes.reserve(seeds.size());
  for (std::uint64_t seed : seeds) scenes.push_back(GenerateDensePack(seed));
  if (seeds.empty()) {
    for (const std::filesystem::path& file : SuiteFiles(suite)) scenes.push_back(LoadScenario(file));
  }
  return scenes;
}

SuiteRole RoleOf(std::string_view suite) {
  if (IsVft(suite) || suite == "dense-report") return SuiteRole::kReport;
  if (suite == "pmbs-random-hard" || suite == "dense-dev") return SuiteRole::kDevelopment;
  return SuiteRole::kOther;
}

std::string_view SuiteRoleName(SuiteRole role) {
  switch (role) {
    case SuiteRole::kDevelopment:
      return "development";
    case SuiteRole::kReport:
      return "report";
    case SuiteRole::kOther:
      return "other";
  }
  return "other";
}

double DefaultCollisionMargin_m(std::string_view suite) { return IsVft(suite) ? kPublishedMargin_m : 0.0; }

double DefaultCollisionMarginForFile_m(const std::filesystem::path& scene_file) {
  std::error_code ec;
  const std::filesystem::path dir = std::filesystem::weakly_canonical(scene_file, ec).parent_path();
  for (std::string_view suite : {"vft-simple", "vft-hard"}) {
    const std::filesystem::path published =
        std::filesystem::weakly_canonical(SuiteFiles(suite).front(), ec).parent_path();
    if (!ec && dir == published) return kPublishedMargin_m;
  }
  return 0.0;
}

}  // namespace foresight::sim_hil
