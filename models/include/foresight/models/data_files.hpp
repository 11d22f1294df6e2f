// Where the shipped data lives: the default configurations (config/) and the scene files
// (scenarios/). Looked for in order: --data-dir, $FORESIGHT_DATA_DIR, the install prefix
// (<prefix>/share/foresight, found from the running program's own path), then the source tree
// the program was built from. docs/install.md.
#pragma once

#include <filesystem>
#include <string>
#include <string_view>
#include <vector>

namespace foresight::models {

// One place the data may be: its configuration and scene folders, and why it is on the path.
struct DataRoot {
  std::filesystem::path config_dir;    // drives.yaml, robot.yaml, push_params.yaml, sim.yaml
  std::filesystem::path scenario_dir;  // vft/, pmbs/
  std::string origin;                  // "--data-dir", "FORESIGHT_DATA_DIR", "install prefix", "build tree"
};

// The --data-dir of this process (empty: none). Called by main before any lookup; not thread-safe.
void SetDataDirFlag(const std::filesystem::path& dir);

// Every candidate, in search order (existing or not).
std::vector<DataRoot> DataSearchPath();

// The first candidate whose config folder exists. A --data-dir or $FORESIGHT_DATA_DIR without a
// config/ folder is an error, not skipped. Throws std::runtime_error naming every place tried.
DataRoot FindDataRoot();

// `name` in the found config folder; throws std::runtime_error when the file is not there.
std::filesystem::path DataConfigFile(std::string_view name);

}  // namespace foresight::models
