#include "foresight/rt/realtime.hpp"

#include <gtest/gtest.h>

namespace foresight::rt {
namespace {

TEST(PlannerCpus, WithMoreThanTwoCpusThePlannerGetsEveryAllowedOneButTheCycles) {
  EXPECT_EQ(PlannerCpus(1, {0, 1, 2, 3}, 4), (std::vector<int>{0, 2, 3}));
  EXPECT_EQ(PlannerCpus(3, {1, 2, 3}, 8), (std::vector<int>{1, 2}));  // only what the process may use
}

TEST(PlannerCpus, OnTwoCpusOrAnUnpinnedCycleThePlannerIsLeftAlone) {
  EXPECT_TRUE(PlannerCpus(1, {0, 1}, 2).empty());  // the cycle, at its priority, preempts it
  EXPECT_TRUE(PlannerCpus(0, {0}, 1).empty());
  EXPECT_TRUE(PlannerCpus(-1, {0, 1, 2, 3}, 4).empty());  // the cycle may run anywhere
  EXPECT_TRUE(PlannerCpus(1, {1}, 4).empty());            // nothing left beside the cycle's CPU
  EXPECT_TRUE(PlannerCpus(5, {0, 1, 2}, 3).empty());      // a cycle CPU this process may not use
}

}  // namespace
}  // namespace foresight::rt
