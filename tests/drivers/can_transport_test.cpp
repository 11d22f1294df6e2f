#include "foresight/drivers/can_transport.hpp"

#include <gtest/gtest.h>
#include <linux/can/error.h>

namespace foresight::drivers {
namespace {

TEST(ApplyErrorFrame, BusOffThenRestart) {
  TransportStats stats;
  ApplyErrorFrame(MakeBusStateErrorFrame(BusState::kBusOff, false), stats);
  EXPECT_EQ(stats.state, BusState::kBusOff);
  EXPECT_EQ(stats.bus_off_events, 1u);
  // A repeated bus-off report is the same event.
  ApplyErrorFrame(MakeBusStateErrorFrame(BusState::kBusOff, false), stats);
  EXPECT_EQ(stats.bus_off_events, 1u);
  ApplyErrorFrame(MakeBusStateErrorFrame(BusState::kErrorActive, true), stats);
  EXPECT_EQ(stats.state, BusState::kErrorActive);
  EXPECT_EQ(stats.restarts, 1u);
  EXPECT_EQ(stats.error_frames, 3u);
}

TEST(ApplyErrorFrame, ControllerLevelsAndCounters) {
  TransportStats stats;
  CanFrame f = MakeBusStateErrorFrame(BusState::kErrorWarning, false);
  f.id |= CAN_ERR_CNT;
  f.data[6] = 97;
  f.data[7] = 12;
  ApplyErrorFrame(f, stats);
  EXPECT_EQ(stats.state, BusState::kErrorWarning);
  EXPECT_EQ(stats.tx_error_counter, 97);
  EXPECT_EQ(stats.rx_error_counter, 12);
  ApplyErrorFrame(MakeBusStateErrorFrame(BusState::kErrorPassive, false), stats);
  EXPECT_EQ(stats.state, BusState::kErrorPassive);
  EXPECT_STREQ(BusStateName(stats.state), "error-passive");
}

TEST(ApplyErrorFrame, ControllerRxOverflowCountsAsDropped) {
  TransportStats stats;
  CanFrame f;
  f.error = true;
  f.id = CAN_ERR_CRTL;
  f.dlc = 8;
  f.data[1] = CAN_ERR_CRTL_RX_OVERFLOW;
  ApplyErrorFrame(f, stats);
  EXPECT_EQ(stats.rx_dropped, 1u);
}

}  // namespace
}  // namespace foresight::drivers
