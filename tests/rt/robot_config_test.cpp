#include "foresight/rt/robot_config.hpp"

#include <gtest/gtest.h>

#include <fstream>
#include <sstream>

namespace foresight::rt {
namespace {

std::string Shipped() {
  std::ifstream in(std::filesystem::path(FORESIGHT_CONFIG_DIR) / "robot.yaml");
  std::ostringstream s;
  s << in.rdbuf();
  return s.str();
}

// The shipped file with one line replaced (the first line containing `from`).
std::string With(const std::string& from, const std::string& to) {
  std::string text = Shipped();
  const std::size_t at = text.find(from);
  EXPECT_NE(at, std::string::npos) << from;
  const std::size_t end = text.find('\n', at);
  return text.substr(0, at) + to + text.substr(end);
}

std::string ErrorOf(const std::string& text) {
  try {
    ParseRobotConfig(text, "robot.yaml", FORESIGHT_CONFIG_DIR);
  } catch (const RobotConfigError& e) {
    return e.what();
  }
  return "(no error)";
}

TEST(RobotConfig, TheShippedFileLoadsWithItsDevices) {
  const RobotConfig c = LoadRobotConfig(std::filesystem::path(FORESIGHT_CONFIG_DIR) / "robot.yaml");
  EXPECT_EQ(c.can_interface, "can0");
  EXPECT_EQ(c.planner, "mcts");
  EXPECT_EQ(c.budget_ms, 200.0);
  EXPECT_EQ(c.threads, 2);
  EXPECT_EQ(c.controller.realtime.fifo_priority, 80);
  EXPECT_EQ(c.controller.mission.home_B_m, Eigen::Vector3d(0.45, 0.0, 0.30));
  EXPECT_EQ(c.controller.estop_can_id, 0x010u);
  EXPECT_EQ(c.controller.devices.nodes.size(), 7u);
  EXPECT_EQ(c.camera.kind, CameraSourceConfig::Kind::kShm);
  EXPECT_EQ(c.camera.segment, "/foresight-camera");
  EXPECT_EQ(c.camera.watchdog_ms, 2000.0);
}

TEST(RobotConfig, TheCameraSourceIsCheckedWhereItIsWritten) {
  EXPECT_EQ(ErrorOf(With("  source: shm ", "  source: usb ")),
            "robot.yaml:31:11: camera.source: expected shm or replay, got 'usb'");
  EXPECT_EQ(ErrorOf(With("  segment: /foresight-camera", "  segment: foresight/camera")),
            "robot.yaml:32:12: camera.segment: expected a shared-memory name like /foresight-camera");
  EXPECT_EQ(ErrorOf(With("  source: shm ", "  source: replay ")), "robot.yaml:31:3: camera: missing key 'directory'");
  // An unknown node at the top level, as in a section: named, never ignored.
  EXPECT_EQ(ErrorOf(With("camera:", "cameras:")), "robot.yaml:30:1: (top level): unknown key 'cameras'");
}

TEST(RobotConfig, TheCameraSelfCheckReachesThePerceptionThread) {
  const std::string held = "  held_min_top_m: 0.12";
  const RobotConfig c =
      ParseRobotConfig(With(held, held + "\n  self_check: {correct: true, warn_tilt_deg: 0.5, warn_height_mm: 4}"),
                       "robot.yaml", FORESIGHT_CONFIG_DIR);
  const CameraObserverConfig o = CameraObserverSettings(c.camera);
  EXPECT_TRUE(o.perception.table_plane.correct);
  EXPECT_EQ(o.perception.table_plane.warn_tilt_deg, 0.5);
  EXPECT_DOUBLE_EQ(o.perception.table_plane.warn_height_m, 0.004);
  EXPECT_FALSE(
      CameraObserverSettings(LoadRobotConfig(std::filesystem::path(FORESIGHT_CONFIG_DIR) / "robot.yaml").camera)
          .perception.table_plane.correct);  // off unless asked
  EXPECT_EQ(ErrorOf(With(held, held + "\n  self_check: {correct: yes}")),
            "robot.yaml:35:25: camera.self_check.correct: expected true or false");
  EXPECT_EQ(ErrorOf(With(held, held + "\n  self_check: {tilt: 1}")),
            "robot.yaml:35:16: camera.self_check: unknown key 'tilt'");
}

TEST(RobotConfig, ErrorsNameTheFileTheLineAndTheKey) {
  // Missing key: where the mapping starts (its first line is blank here, so its first key).
  EXPECT_EQ(ErrorOf(With("  safe_height_m:", "")), "robot.yaml:14:3: mission: missing key 'safe_height_m'");
  // Wrong type.
  EXPECT_EQ(ErrorOf(With("  threads: 2", "  threads: two")),
            "robot.yaml:28:12: planner.threads: expected an integer in 1..64, got 'two'");
  EXPECT_EQ(ErrorOf(With("  home_B_m:", "  home_B_m: 0.45")), "robot.yaml:17:13: mission.home_B_m: expected [x, y, z]");
  // A misspelt key is not a silent default.
  EXPECT_EQ(ErrorOf(With("  grasp_force_n: 40", "  grasp_force: 40")),
            "robot.yaml:16:3: mission: unknown key 'grasp_force'");
  // A planner that does not exist, a devices file that does not.
  EXPECT_EQ(ErrorOf(With("  kind: mcts", "  kind: astar")),
            "robot.yaml:26:9: planner.kind: expected mcts, greedy, grasp-only or vft150, got 'astar'");
  EXPECT_NE(
      ErrorOf(With("devices: drives.yaml", "devices: nowhere.yaml")).find("robot.yaml:4:10: devices: no such file"),
      std::string::npos);
  EXPECT_NE(ErrorOf("mission: [").find("robot.yaml:1:"), std::string::npos);
}

}  // namespace
}  // namespace foresight::rt
