#include "foresight/rt/clock.hpp"

#include <gtest/gtest.h>

namespace foresight::rt {
namespace {

using std::chrono::milliseconds;

TEST(VirtualClock, MovesOnlyWhenToldAndNeverBack) {
  VirtualClock clock(TimePoint(milliseconds(10)));
  EXPECT_EQ(clock.Now(), TimePoint(milliseconds(10)));
  EXPECT_EQ(clock.SleepUntil(TimePoint(milliseconds(14))), TimePoint(milliseconds(14)));
  EXPECT_EQ(clock.SleepUntil(TimePoint(milliseconds(12))),
            TimePoint(milliseconds(14)));  // a past deadline returns at once
  clock.Advance(milliseconds(3));
  EXPECT_EQ(clock.Now(), TimePoint(milliseconds(17)));
  clock.Advance(milliseconds(-5));
  EXPECT_EQ(clock.Now(), TimePoint(milliseconds(17)));
}

TEST(WallClock, SleepsToAnAbsoluteDeadlineAndNotBefore) {
  WallClock clock;
  const TimePoint deadline = clock.Now() + milliseconds(2);
  EXPECT_GE(clock.SleepUntil(deadline), deadline);
  const TimePoint past = clock.Now() - milliseconds(5);
  EXPECT_GE(clock.SleepUntil(past), past);
}

}  // namespace
}  // namespace foresight::rt
