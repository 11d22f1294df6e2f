#include "foresight/drivers/device_config.hpp"
#include "test_files.hpp"

#include <gtest/gtest.h>

#include <string>

namespace foresight::drivers {
namespace {

// Six minimal axes; tests append or alter nodes.
std::string Axes(int first_joint = 0) {
  std::string text;
  for (int j = first_joint; j < 6; ++j) {
    const std::string id = std::to_string(j + 1), joint = std::to_string(j);
    text.append("  - {name: j").append(joint).append(", node_id: ").append(id);
    text.append(", role: arm_axis, joint: ").append(joint);
    text.append(", rpdo: [{cob_id: 0x20").append(id).append(", map: [controlword, target_position]}]");
    text.append(", tpdo: [{cob_id: 0x18").append(id).append(", map: [statusword, position_actual]}]}\n");
  }
  return text;
}

const char* kBus = "bus: {bitrate_bps: 1000000, cycle_rate_hz: 250}\nnodes:\n";

std::string ErrorOf(const std::string& yaml) {
  try {
    ParseDeviceConfig(yaml, "test.yaml");
  } catch (const DeviceConfigError& e) {
    return e.what();
  }
  return "no error";
}

TEST(DeviceConfig, DefaultFileHasSixAxesAndAGripper) {
  const DeviceConfig c = LoadDeviceConfig(foresight::testing::SourceConfigFile("drives.yaml"));
  ASSERT_EQ(c.nodes.size(), 7u);
  EXPECT_EQ(c.bus.bitrate_bps, 1e6);
  EXPECT_EQ(c.bus.cycle_rate_hz, 250.0);
  EXPECT_EQ(c.bus.CyclePeriodNs(), 4'000'000);
  for (int j = 0; j < 6; ++j) {
    const NodeConfig& n = c.nodes[static_cast<std::size_t>(c.AxisNode(j))];
    EXPECT_EQ(n.role, NodeRole::kArmAxis);
    EXPECT_EQ(n.rpdos[0].ByteLength(), 6);
    EXPECT_EQ(n.tpdos[0].ByteLength(), 6);
  }
  const NodeConfig& g = c.nodes[static_cast<std::size_t>(c.GripperNode())];
  EXPECT_EQ(g.node_id, 7);
  EXPECT_EQ(g.rpdos[0].cob_id, 0x207u);
  EXPECT_EQ(g.tpdos[0].ByteLength(), 8);
  EXPECT_EQ(g.heartbeat_timeout_ms, 250);
  EXPECT_EQ(c.nodes[2].axis.max_position_rad, 3.14159);
}

TEST(DeviceConfig, MinimalConfigParsesWithDefaults) {
  const DeviceConfig c = ParseDeviceConfig(std::string(kBus) + Axes(), "test.yaml");
  EXPECT_EQ(c.nodes.size(), 6u);
  EXPECT_EQ(c.GripperNode(), -1);
  EXPECT_EQ(c.nodes[0].heartbeat_period_ms, 100);
  EXPECT_EQ(c.nodes[0].axis.counts_per_rad, 100000.0);
}

TEST(DeviceConfig, ErrorsNameFileLineKeyAndExpectation) {
  const std::string bus = kBus;
  EXPECT_EQ(ErrorOf(bus + "  - {name: x, role: arm_axis, joint: 0}\n" + Axes(1)),
            "test.yaml:3:5: nodes[0]: missing key 'node_id'");
  EXPECT_EQ(ErrorOf(bus + "  - {name: x, node_id: 200, role: arm_axis}\n"),
            "test.yaml:3:24: nodes[0].node_id: expected an integer in 1..127, got '200'");
  EXPECT_EQ(ErrorOf(bus + "  - {name: x, nod_id: 2}\n"), "test.yaml:3:15: nodes[0]: unknown key 'nod_id'");
  EXPECT_EQ(ErrorOf(bus + "  - {name: x, node_id: 2, role: wheel}\n"),
            "test.yaml:3:33: nodes[0].role: expected arm_axis or gripper, got 'wheel'");
  EXPECT_EQ(ErrorOf(bus + Axes(1) +
                    "  - {name: j0, node_id: 1, role: arm_axis, joint: 0, rpdo: [{cob_id: 0x100, map: [controlword]}], "
                    "tpdo: []}\n"),
            "test.yaml:8:70: nodes[5].rpdo[0].cob_id: expected an integer in 0x181..0x57f, got '0x100'");
  EXPECT_EQ(
      ErrorOf(
          bus +
          "  - {name: j0, node_id: 1, role: arm_axis, joint: 0, rpdo: [{cob_id: 0x201, map: [speed]}], tpdo: []}\n"),
      "test.yaml:3:83: nodes[0].rpdo[0].map[0]: unknown object 'speed' (expected controlword, modes_of_operation, "
      "target_position, max_torque, statusword, modes_of_operation_display, position_actual, velocity_actual or "
      "torque_actual)");
  EXPECT_EQ(ErrorOf(bus + "  - {name: j0, node_id: 1, role: arm_axis, joint: 0, rpdo: [{cob_id: 0x201, map: "
                          "[target_position, position_actual, controlword]}], tpdo: []}\n"),
            "test.yaml:3:82: nodes[0].rpdo[0].map: maps 10 bytes, a PDO carries at most 8");
  EXPECT_EQ(
      ErrorOf(bus + "  - {name: j0, node_id: 1, role: arm_axis, joint: 0, rpdo: [{cob_id: 0x201, map: [controlword]}], "
                    "tpdo: [{cob_id: 0x181, map: [statusword, position_actual]}]}\n"),
      "test.yaml:3:5: nodes[0]: role arm_axis needs 'target_position' mapped in a RPDO");
  EXPECT_EQ(ErrorOf(bus + Axes() +
                    "  - {name: g, node_id: 1, role: gripper, rpdo: [{cob_id: 0x207, map: [controlword]}], "
                    "tpdo: [{cob_id: 0x187, map: [statusword]}]}\n"),
            "test.yaml:9:5: nodes[6]: role gripper needs 'target_position' mapped in a RPDO");
  EXPECT_EQ(ErrorOf(bus + Axes(1)), "test.yaml:3:3: nodes: no arm_axis node drives joint 0");
}

TEST(DeviceConfig, CrossNodeConflictsAreErrors) {
  const std::string bus = kBus;
  std::string dup_id = Axes();
  dup_id.replace(dup_id.find("node_id: 2"), 10, "node_id: 1");
  EXPECT_EQ(ErrorOf(bus + dup_id), "test.yaml:4:25: nodes[1].node_id: node id 1 already used by nodes[0]");
  std::string dup_cob = Axes();
  dup_cob.replace(dup_cob.find("0x182"), 5, "0x181");
  EXPECT_EQ(ErrorOf(bus + dup_cob),
            "test.yaml:4:132: nodes[1].tpdo[0].cob_id: COB-ID 0x181 already used by nodes[0].tpdo[0].cob_id");
  std::string dup_joint = Axes();
  dup_joint.replace(dup_joint.find("joint: 1"), 8, "joint: 0");
  EXPECT_EQ(ErrorOf(bus + dup_joint), "test.yaml:4:51: nodes[1].joint: joint 0 already driven by nodes[0]");
}

TEST(DeviceConfig, BusAndSyntaxErrors) {
  EXPECT_EQ(ErrorOf("bus: {bitrate_bps: fast, cycle_rate_hz: 250}\nnodes: []\n"),
            "test.yaml:1:20: bus.bitrate_bps: expected an integer in 10000..1000000, got 'fast'");
  EXPECT_EQ(ErrorOf("bus: {bitrate_bps: 1000000}\nnodes: []\n"), "test.yaml:1:6: bus: missing key 'cycle_rate_hz'");
  EXPECT_EQ(ErrorOf("bus: {bitrate_bps: 1000000, cycle_rate_hz: 250\n"),
            "test.yaml:2:1: YAML syntax error: end of map flow not found");
  EXPECT_EQ(
      ErrorOf(std::string(kBus) + "  - {name: j0, node_id: 1, role: arm_axis, joint: 0, heartbeat_period_ms: 100, "
                                  "heartbeat_timeout_ms: 400}\n"),
      "test.yaml:3:102: nodes[0].heartbeat_timeout_ms: expected an integer in 101..299, got '400'");
}

TEST(DeviceConfig, UnreadableFileNamesThePath) {
  try {
    LoadDeviceConfig("/nonexistent/drives.yaml");
    FAIL();
  } catch (const DeviceConfigError& e) {
    EXPECT_STREQ(e.what(), "/nonexistent/drives.yaml: cannot read the device configuration");
  }
}

}  // namespace
}  // namespace foresight::drivers
