#include "foresight/perception/tracking.hpp"

#include <gtest/gtest.h>

#include <array>
#include <vector>

namespace foresight::perception {
namespace {

using models::ShapeClass;

TrackDetection Det(double x, double y, ShapeClass c, std::array<float, 2> chroma, double area = 0.002) {
  return {{x, y}, c, area, chroma};
}

constexpr std::array<float, 2> kBlue = {0.21f, 0.33f}, kOrange = {0.57f, 0.33f}, kGreen = {0.27f, 0.49f};

TEST(TrackingStage, KeepsIdentitiesWhenObjectsMoveAndComeInAnotherOrder) {
  const TrackingStage stage({});
  TrackerState state;
  std::array<int, 8> ids{};
  const std::vector<TrackDetection> first = {Det(0.50, 0.00, ShapeClass::kCube, kBlue),
                                             Det(0.55, 0.00, ShapeClass::kRect, kOrange, 0.004),
                                             Det(0.50, 0.05, ShapeClass::kCube, kGreen)};
  stage.Calc(first, &state, ids);
  EXPECT_EQ(ids[0], 0);
  EXPECT_EQ(ids[1], 1);
  EXPECT_EQ(ids[2], 2);
  // The rect was pushed 12 cm; the list comes in another order.
  const std::vector<TrackDetection> second = {Det(0.502, 0.051, ShapeClass::kCube, kGreen),
                                              Det(0.67, 0.01, ShapeClass::kRect, kOrange, 0.004),
                                              Det(0.501, 0.001, ShapeClass::kCube, kBlue)};
  stage.Calc(second, &state, ids);
  EXPECT_EQ(ids[0], 2);
  EXPECT_EQ(ids[1], 1);
  EXPECT_EQ(ids[2], 0);
}

TEST(TrackingStage, NearbyObjectsOfOneColourKeepTheirOwnIds) {
  // Two green cubes 5 cm apart both move 1 cm: the assignment is global, not greedy.
  const TrackingStage stage({});
  TrackerState state;
  std::array<int, 4> ids{};
  stage.Calc(
      std::vector<TrackDetection>{Det(0.50, 0.0, ShapeClass::kCube, kGreen), Det(0.55, 0.0, ShapeClass::kCube, kGreen)},
      &state, ids);
  stage.Calc(
      std::vector<TrackDetection>{Det(0.56, 0.0, ShapeClass::kCube, kGreen), Det(0.51, 0.0, ShapeClass::kCube, kGreen)},
      &state, ids);
  EXPECT_EQ(ids[0], 1);
  EXPECT_EQ(ids[1], 0);
}

TEST(TrackingStage, NewObjectsGetNewIdsAndLostOnesAreForgotten) {
  TrackingConfig config;
  config.keep_missed_frames = 2;
  const TrackingStage stage(config);
  TrackerState state;
  std::array<int, 4> ids{};
  stage.Calc(std::vector<TrackDetection>{Det(0.50, 0.0, ShapeClass::kCube, kGreen)}, &state, ids);
  // Gone for two frames: still remembered; it comes back with its id.
  stage.Calc(std::vector<TrackDetection>{}, &state, ids);
  stage.Calc(std::vector<TrackDetection>{}, &state, ids);
  EXPECT_EQ(state.num_tracks, 1);
  stage.Calc(std::vector<TrackDetection>{Det(0.50, 0.0, ShapeClass::kCube, kGreen)}, &state, ids);
  EXPECT_EQ(ids[0], 0);
  // Gone for three frames: forgotten; a far-away object is new either way.
  for (int f = 0; f < 3; ++f) stage.Calc(std::vector<TrackDetection>{}, &state, ids);
  EXPECT_EQ(state.num_tracks, 0);
  stage.Calc(
      std::vector<TrackDetection>{Det(0.50, 0.0, ShapeClass::kCube, kGreen), Det(0.70, 0.2, ShapeClass::kCube, kBlue)},
      &state, ids);
  EXPECT_EQ(ids[0], 1);
  EXPECT_EQ(ids[1], 2);
}

TEST(TrackingStage, RefusesPairsBeyondTheGate) {
  const TrackingStage stage({});
  TrackDetection a = Det(0.5, 0.0, ShapeClass::kCube, kGreen), b = a;
  b.centroid_W.x() += 0.25;  // beyond max_distance_m
  EXPECT_TRUE(std::isinf(stage.Cost(a, b)));
  b = a;
  b.chroma = kOrange;  // same place, another colour
  EXPECT_TRUE(std::isinf(stage.Cost(a, b)));
  EXPECT_DOUBLE_EQ(stage.Cost(a, a), 0.0);
}

}  // namespace
}  // namespace foresight::perception
