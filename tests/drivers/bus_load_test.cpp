#include "foresight/drivers/bus_load.hpp"
#include "test_files.hpp"

#include <gtest/gtest.h>

namespace foresight::drivers {
namespace {

TEST(BusLoad, FrameBits) {
  EXPECT_EQ(FrameBitsNominal(0), 47);
  EXPECT_EQ(FrameBitsNominal(8), 111);
  EXPECT_EQ(FrameBitsWorstCase(0), 55);
  EXPECT_EQ(FrameBitsWorstCase(6), 115);
  EXPECT_EQ(FrameBitsWorstCase(8), 135);
  EXPECT_EQ(FrameBitsNominal(8, true), 131);
  EXPECT_EQ(FrameBitsWorstCase(8, true), 131 + 29);
}

TEST(BusLoad, DefaultConfigurationFitsAt250HzNotAt1kHz) {
  const DeviceConfig c = LoadDeviceConfig(foresight::testing::SourceConfigFile("drives.yaml"));
  const BusLoad load = ComputeBusLoad(c);
  // SYNC 55 + 12 x 115 (axis PDOs) + 2 x 135 (gripper PDOs) + 7 heartbeats x 65 bits every 25 cycles.
  EXPECT_NEAR(load.bits_per_cycle_worst, 55 + 12 * 115 + 2 * 135 + 7 * 65 * 0.04, 1e-9);
  EXPECT_NEAR(load.load_worst, load.bits_per_cycle_worst / 4000.0, 1e-12);
  EXPECT_LE(load.load_worst, kBusLoadBudget);
  EXPECT_GT(load.load_nominal, 0.3);
  EXPECT_NEAR(load.frames_per_cycle, 15.28, 1e-9);
  EXPECT_GT(ComputeBusLoad(c, 1000.0).load_worst, 1.0);
}

}  // namespace
}  // namespace foresight::drivers
