#include "foresight/perception/target.hpp"
#include "foresight/sim_hil/scenario.hpp"

#include <gtest/gtest.h>

#include <array>
#include <cmath>

namespace foresight::perception {
namespace {

cv::Vec3b Shaded(const std::array<int, 3>& rgb, double light) {
  return {static_cast<std::uint8_t>(std::lround(rgb[0] * light)),
          static_cast<std::uint8_t>(std::lround(rgb[1] * light)),
          static_cast<std::uint8_t>(std::lround(rgb[2] * light))};
}

TEST(HsvRange, HoldsThePublishedTargetUnderShadingAndNoOtherPaletteColour) {
  const HsvRange range;
  for (double light = 0.5; light <= 1.0; light += 0.05) {
    const cv::Vec3b t = Shaded({78, 121, 167}, light);
    EXPECT_TRUE(range.Contains(t[0], t[1], t[2])) << light;
    for (const auto& other : sim_hil::kPublishedClutterRgb255) {
      const cv::Vec3b o = Shaded(other, light);
      EXPECT_FALSE(range.Contains(o[0], o[1], o[2])) << other[0] << "," << other[1] << "," << other[2];
    }
  }
  EXPECT_FALSE(range.Contains(140, 140, 133)) << "the table";
  // A range through red wraps around 0 deg.
  const HsvRange red{340.0, 20.0, 0.3, 1.0, 0.2, 1.0};
  EXPECT_TRUE(red.Contains(255, 87, 89));
  EXPECT_TRUE(red.Contains(255, 80, 40));
  EXPECT_FALSE(red.Contains(78, 121, 167));
}

// A 10 x 10 grid with instances painted in given colours.
struct Painted {
  models::HeightmapGrid grid{{}, 0.002, 10, 10};
  Heightmap hm;
  Segmentation seg;
  explicit Painted(const std::vector<std::pair<int, cv::Vec3b>>& rows_colours) {
    hm.rgb = cv::Mat(10, 10, CV_8UC3, cv::Scalar(140, 140, 133));
    seg.labels = cv::Mat(10, 10, CV_32SC1, cv::Scalar(-1));
    seg.cells.resize(200);
    seg.ranges.resize(10);
    int used = 0;
    for (const auto& [row, colour] : rows_colours) {
      const int i = seg.num_instances++;
      seg.ranges[static_cast<std::size_t>(i)] = {used, used + 10};
      for (int c = 0; c < 10; ++c) {
        hm.rgb.at<cv::Vec3b>(row, c) = colour;
        seg.labels.at<std::int32_t>(row, c) = i;
        seg.cells[static_cast<std::size_t>(used++)] = row * 10 + c;
      }
    }
  }
};

TEST(TargetStage, FindsTheOneInstanceInTheTargetColour) {
  const Painted p({{1, {242, 142, 43}}, {3, {76, 118, 163}}, {5, {89, 161, 79}}});
  const TargetStage stage({});
  std::array<double, 3> scores{};
  TargetResult r;
  stage.Calc(p.seg, p.hm, scores, &r);
  EXPECT_EQ(r.status, TargetStatus::kFound);
  EXPECT_EQ(r.instance, 1);
  EXPECT_DOUBLE_EQ(r.score, 1.0);
  EXPECT_DOUBLE_EQ(scores[0], 0.0);
}

TEST(TargetStage, SaysNotFoundAndAmbiguousRatherThanGuessing) {
  const TargetStage stage({});
  std::array<double, 2> scores{};
  TargetResult r;
  const Painted none({{1, {242, 142, 43}}, {3, {89, 161, 79}}});
  stage.Calc(none.seg, none.hm, scores, &r);
  EXPECT_EQ(r.status, TargetStatus::kNotFound);
  EXPECT_EQ(r.instance, -1);
  const Painted two({{1, {78, 121, 167}}, {3, {70, 110, 150}}});
  stage.Calc(two.seg, two.hm, scores, &r);
  EXPECT_EQ(r.status, TargetStatus::kAmbiguous);
  EXPECT_EQ(r.instance, -1);
  EXPECT_EQ(r.candidates, 2);
}

TEST(TargetStage, RejectsAnEmptyFraction) {
  try {
    TargetStage({HsvRange{}, 0.0});
    FAIL();
  } catch (const std::invalid_argument& e) {
    EXPECT_STREQ(e.what(), "perception config: target.min_fraction is 0, expected in (0, 1]");
  }
}

}  // namespace
}  // namespace foresight::perception
