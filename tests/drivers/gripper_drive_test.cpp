#include "foresight/drivers/gripper_drive.hpp"

#include "foresight/drivers/cia402.hpp"

#include <gtest/gtest.h>

namespace foresight::drivers {
namespace {

DriveProcessData Feedback(double opening_mm, std::uint16_t extra = 0) {
  DriveProcessData d;
  d.statusword = EncodeStatusword(Cia402State::kOperationEnabled, extra);
  d.position_actual = static_cast<std::int32_t>(opening_mm * 1000.0);
  return d;
}

TEST(GripperDrive, ClampsTargetAndForce) {
  GripperDrive g(GripperConfig{});
  DriveProcessData cmd;
  g.Update(Feedback(50.0), true, cmd);
  g.Command(120.0, 1000.0);
  g.Update(Feedback(50.0), true, cmd);
  EXPECT_EQ(cmd.target_position, 85000);
  EXPECT_EQ(cmd.max_torque, 1000);
  g.Command(-5.0, 117.5);
  g.Update(Feedback(50.0), true, cmd);
  EXPECT_EQ(cmd.target_position, 0);
  EXPECT_EQ(cmd.max_torque, 500);
}

TEST(GripperDrive, SetPointHandshake) {
  GripperDrive g(GripperConfig{});
  DriveProcessData cmd;
  g.Command(10.0, 50.0);
  EXPECT_EQ(g.Update(Feedback(50.0), true, cmd), controlword::kNewSetPoint);
  // Held until the drive acknowledges, then dropped.
  EXPECT_EQ(g.Update(Feedback(50.0), true, cmd), controlword::kNewSetPoint);
  EXPECT_EQ(g.Update(Feedback(49.0, statusword::kSetPointAcknowledge), true, cmd), 0);
  EXPECT_EQ(g.Update(Feedback(48.0), true, cmd), 0);
}

TEST(GripperDrive, StoppingShortOfTheClosureIsAGrasp) {
  GripperConfig config;
  GripperDrive g(config);
  DriveProcessData cmd;
  g.Update(Feedback(85.0), true, cmd);
  g.Command(0.0, 100.0);
  g.Update(Feedback(85.0), true, cmd);
  g.Update(Feedback(84.0, statusword::kSetPointAcknowledge), true, cmd);
  for (double mm = 83.0; mm > 40.0; mm -= 1.0) g.Update(Feedback(mm), true, cmd);
  EXPECT_FALSE(g.status().grasp_detected);
  for (int i = 0; i < config.settle_cycles; ++i) g.Update(Feedback(40.0), true, cmd);
  EXPECT_FALSE(g.status().grasp_detected);  // the first still cycle is the stop itself
  g.Update(Feedback(40.0), true, cmd);
  EXPECT_TRUE(g.status().grasp_detected);
  EXPECT_DOUBLE_EQ(g.status().object_width_mm, 40.0);
}

TEST(GripperDrive, ReachingTheTargetIsNoGrasp) {
  GripperConfig config;
  GripperDrive g(config);
  DriveProcessData cmd;
  g.Update(Feedback(20.0), true, cmd);
  g.Command(0.0, 100.0);
  g.Update(Feedback(20.0), true, cmd);
  g.Update(Feedback(19.0, statusword::kSetPointAcknowledge), true, cmd);
  for (double mm = 18.0; mm >= 0.0; mm -= 1.0) g.Update(Feedback(mm), true, cmd);
  for (int i = 0; i < 2 * config.settle_cycles; ++i) g.Update(Feedback(0.0, statusword::kTargetReached), true, cmd);
  EXPECT_FALSE(g.status().grasp_detected);
  EXPECT_TRUE(g.status().target_reached);
}

TEST(GripperDrive, DisabledTracksTheFingers) {
  GripperDrive g(GripperConfig{});
  DriveProcessData cmd;
  g.Command(0.0, 100.0);
  EXPECT_EQ(g.Update(Feedback(33.0), false, cmd), 0);
  EXPECT_EQ(cmd.target_position, 33000);
  EXPECT_EQ(cmd.max_torque, 0);
}

}  // namespace
}  // namespace foresight::drivers
