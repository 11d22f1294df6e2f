// The simulator's configuration (bench/hil_simulator.hpp, config/sim.yaml): any text either parses
// or is refused with a HilConfigError. Its devices file is looked up (only checked to exist) in a
// scratch folder holding a copy of drives.yaml.
#include "fuzz_support.hpp"
#include "fuzz_targets.hpp"

#include "foresight/bench/hil_simulator.hpp"

namespace foresight::fuzz {

int FuzzSimYaml(const std::uint8_t* data, std::size_t size) {
  static const std::filesystem::path base_dir = ScratchConfigDir("sim", {"drives.yaml"});
  try {
    const bench::HilConfig config = bench::ParseHilConfig(AsText(data, size), "sim.yaml", base_dir);
    if (config.camera_slots < 2 || config.camera_slots > 64) Finding("sim.yaml: camera.slots outside 2..64 accepted");
  } catch (const bench::HilConfigError&) {
    return 0;  // refused with the documented error
  }
  return 0;
}

}  // namespace foresight::fuzz
