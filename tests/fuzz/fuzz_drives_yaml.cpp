// The device configuration (drivers/device_config.hpp, config/drives.yaml): any text either
// parses or is refused with a DeviceConfigError; what parses answers its node queries.
#include "fuzz_support.hpp"
#include "fuzz_targets.hpp"

#include "foresight/drivers/device_config.hpp"

namespace foresight::fuzz {

int FuzzDrivesYaml(const std::uint8_t* data, std::size_t size) {
  drivers::DeviceConfig config;
  try {
    config = drivers::ParseDeviceConfig(AsText(data, size), "drives.yaml");
  } catch (const drivers::DeviceConfigError&) {
    return 0;  // refused with the documented error
  }
  // A parsed configuration names valid node indexes (or -1) for every joint and the gripper.
  const int nodes = static_cast<int>(config.nodes.size());
  for (int joint = 0; joint < drivers::kArmJoints; ++joint) {
    const int node = config.AxisNode(joint);
    if (node < -1 || node >= nodes) Finding("drives.yaml: AxisNode out of range");
  }
  const int gripper = config.GripperNode();
  if (gripper < -1 || gripper >= nodes) Finding("drives.yaml: GripperNode out of range");
  if (config.bus.CyclePeriodNs() <= 0) Finding("drives.yaml: a parsed cycle rate gives no positive period");
  return 0;
}

}  // namespace foresight::fuzz
