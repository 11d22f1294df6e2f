#include "foresight/models/data_files.hpp"

#include <cstdlib>
#include <stdexcept>
#include <system_error>

#ifndef FORESIGHT_SOURCE_DIR
#error "FORESIGHT_SOURCE_DIR must name the source tree (the build-tree fallback)"
#endif

namespace foresight::models {
namespace {

std::filesystem::path& FlagDir() {
  static std::filesystem::path dir;
  return dir;
}

// The installed layout: <dir>/config and <dir>/scenarios.
DataRoot Installed(const std::filesystem::path& dir, std::string origin) {
  return {dir / "config", dir / "scenarios", std::move(origin)};
}

// <prefix>/share/foresight, where the running program is <prefix>/bin/foresight.
std::filesystem::path InstallDataDir() {
  std::error_code ec;
  const std::filesystem::path exe = std::filesystem::read_symlink("/proc/self/exe", ec);
  if (ec || exe.empty()) return {};
  return exe.parent_path().parent_path() / "share" / "foresight";
}

bool IsExplicit(const DataRoot& root) { return root.origin == "--data-dir" || root.origin == "FORESIGHT_DATA_DIR"; }

}  // namespace

void SetDataDirFlag(const std::filesystem::path& dir) { FlagDir() = dir; }

std::vector<DataRoot> DataSearchPath() {
  std::vector<DataRoot> path;
  if (!FlagDir().empty()) path.push_back(Installed(FlagDir(), "--data-dir"));
  if (const char* env = std::getenv("FORESIGHT_DATA_DIR"); env != nullptr && *env != '\0') {
    path.push_back(Installed(env, "FORESIGHT_DATA_DIR"));
  }
  if (const std::filesystem::path dir = InstallDataDir(); !dir.empty())
    path.push_back(Installed(dir, "install prefix"));
  const std::filesystem::path source = FORESIGHT_SOURCE_DIR;
  path.push_back({source / "config", source / "sim_hil" / "scenarios", "build tree"});
  return path;
}

DataRoot FindDataRoot() {
  std::string tried;
  for (const DataRoot& root : DataSearchPath()) {
    std::error_code ec;
    if (std::filesystem::is_directory(root.config_dir, ec)) return root;
    if (IsExplicit(root)) {
      throw std::runtime_error(root.origin + " " + root.config_dir.parent_path().string() +
                               ": no config/ folder there (expected the installed layout: config/, scenarios/)");
    }
    tried += "\n  " + root.config_dir.string() + " (" + root.origin + ")";
  }
  throw std::runtime_error("no Foresight data folder found; tried:" + tried +
                           "\n  set --data-dir or FORESIGHT_DATA_DIR to a folder holding config/ and scenarios/");
}

std::filesystem::path DataConfigFile(std::string_view name) {
  const DataRoot root = FindDataRoot();
  std::filesystem::path file = root.config_dir / name;
  std::error_code ec;
  if (!std::filesystem::is_regular_file(file, ec)) {
    throw std::runtime_error(file.string() + ": no such configuration file (data folder from " + root.origin + ")");
  }
  return file;
}

}  // namespace foresight::models
