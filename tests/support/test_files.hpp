// Test support: scratch folders and the message of an expected exception.
#pragma once

#include <unistd.h>

#include <exception>
#include <filesystem>
#include <string>

namespace foresight::testing {

// A shipped configuration file of the source tree (config/NAME), whatever the data search path says.
inline std::filesystem::path SourceConfigFile(const std::string& name) {
  return std::filesystem::path(FORESIGHT_CONFIG_DIR) / name;
}

// A fresh folder under the system's temporary folder, named after the test and the process.
inline std::filesystem::path TempDir(const std::string& name) {
  std::filesystem::path dir =
      std::filesystem::temp_directory_path() / ("foresight-" + name + "-" + std::to_string(getpid()));
  std::filesystem::remove_all(dir);
  std::filesystem::create_directories(dir);
  return dir;
}

// What `f` threw (any std::exception), or "" when it threw nothing.
template <class F>
std::string ErrorOf(F&& f) {
  try {
    f();
  } catch (const std::exception& e) {
    return e.what();
  }
  return "";
}

}  // namespace foresight::testing
