#include "foresight/bench/matching.hpp"

#include <gtest/gtest.h>

namespace foresight::bench {
namespace {

using models::ConvexPolygon;
using models::Footprint;
using models::Vec2;

Footprint Box(double x, double y, double half = 0.02) { return Footprint(ConvexPolygon::Box(Vec2(x, y), half, half)); }

TEST(FootprintIou, KnownOverlaps) {
  EXPECT_NEAR(FootprintIou(Box(0.5, 0.0), Box(0.5, 0.0)), 1.0, 1e-12);
  // Shifted by half a width: intersection 1/2, union 3/2 of one box.
  EXPECT_NEAR(FootprintIou(Box(0.5, 0.0), Box(0.52, 0.0)), 1.0 / 3.0, 0.02);
  EXPECT_EQ(FootprintIou(Box(0.5, 0.0), Box(0.6, 0.0)), 0.0);
}

TEST(CoveredFraction, TheShareOfTheFirstFootprintUnderTheSecond) {
  EXPECT_NEAR(CoveredFraction(Box(0.5, 0.0), Box(0.5, 0.0, 0.05)), 1.0, 1e-12);  // inside a larger one
  EXPECT_NEAR(CoveredFraction(Box(0.5, 0.0, 0.05), Box(0.5, 0.0)), 0.16, 0.01);  // (40 / 100)^2
  EXPECT_NEAR(CoveredFraction(Box(0.5, 0.0), Box(0.52, 0.0)), 0.5, 0.03);        // half a width over
  EXPECT_EQ(CoveredFraction(Box(0.5, 0.0), Box(0.6, 0.0)), 0.0);
}

TEST(MatchByIou, OneToOneInDecreasingIou) {
  // IoUs (40 mm boxes along x): estimate 1 - truth 0: 0.90; estimate 0 - truth 0: 0.78;
  // estimate 0 - truth 1: 0.60; estimate 1 - truth 1: 0.51. Truth 0 goes to estimate 1 first, so
  // estimate 0 takes truth 1 at a 0.5 threshold and nothing at 0.65; estimate 2 overlaps nothing.
  const std::vector<Footprint> truths = {Box(0.5, 0.0), Box(0.515, 0.0)};
  const std::vector<Footprint> estimates = {Box(0.505, 0.0), Box(0.502, 0.0), Box(0.8, 0.0)};
  const IouMatching m = MatchByIou(estimates, truths, 0.5);
  EXPECT_EQ(m.matched, 2);
  EXPECT_EQ(m.estimate_of_truth, (std::vector<int>{1, 0}));
  EXPECT_EQ(m.truth_of_estimate, (std::vector<int>{1, 0, -1}));
  const IouMatching strict = MatchByIou(estimates, truths, 0.65);
  EXPECT_EQ(strict.matched, 1);
  EXPECT_EQ(strict.estimate_of_truth, (std::vector<int>{1, -1}));
  EXPECT_EQ(strict.truth_of_estimate, (std::vector<int>{-1, 0, -1}));
}

}  // namespace
}  // namespace foresight::bench
