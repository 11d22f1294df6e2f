// The controller's configuration (rt/robot_config.hpp, config/robot.yaml): any text either parses
// or is refused with a RobotConfigError. Its file names are resolved in a scratch folder holding
// copies of drives.yaml and push_params.yaml only, and inputs naming a file anywhere else are
// skipped, so the parser never opens a file outside that folder.
#include "fuzz_support.hpp"
#include "fuzz_targets.hpp"

#include "foresight/rt/robot_config.hpp"

#include <yaml-cpp/yaml.h>

namespace foresight::fuzz {
namespace {

// A bare file name (no folder part, not "." or ".."): it resolves inside the scratch folder.
bool IsBareFileName(const std::string& name) {
  return name.find('/') == std::string::npos && name.find('\0') == std::string::npos && name != "." && name != "..";
}

// False when the document names a file the parser would look for outside the scratch folder.
// A document yaml-cpp cannot load is refused by the parser before any file is touched.
bool StaysInScratch(std::string_view text) {
  try {
    const YAML::Node root = YAML::Load(std::string(text));
    if (!root.IsMap()) return true;
    for (const char* key : {"devices", "push_params"}) {
      const YAML::Node v = root[key];
      if (v.IsScalar() && !IsBareFileName(v.Scalar())) return false;
    }
    return true;
  } catch (const YAML::Exception&) {
    return true;
  }
}

}  // namespace

int FuzzRobotYaml(const std::uint8_t* data, std::size_t size) {
  static const std::filesystem::path base_dir = ScratchConfigDir("robot", {"drives.yaml", "push_params.yaml"});
  const std::string_view text = AsText(data, size);
  if (!StaysInScratch(text)) return 0;
  try {
    const rt::RobotConfig config = rt::ParseRobotConfig(text, "robot.yaml", base_dir);
    if (config.devices_path.parent_path() != base_dir) Finding("robot.yaml: devices resolved outside base_dir");
  } catch (const rt::RobotConfigError&) {
    return 0;  // refused with the documented error
  }
  return 0;
}

}  // namespace foresight::fuzz
