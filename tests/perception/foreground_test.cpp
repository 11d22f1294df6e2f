#include "foresight/perception/foreground.hpp"

#include <gtest/gtest.h>

#include <limits>

namespace foresight::perception {
namespace {

TEST(ForegroundStage, KeepsCellsStandingAboveTheTable) {
  const models::HeightmapGrid grid;
  const HeightmapStage heightmap(grid, {});
  Heightmap hm = heightmap.AllocateOutput();
  hm.height_m.setTo(0.002f);  // the table, with noise
  hm.height_m.at<float>(3, 4) = 0.045f;
  hm.height_m.at<float>(3, 5) = 0.01f;  // exactly at the threshold
  hm.height_m.at<float>(3, 6) = std::numeric_limits<float>::quiet_NaN();
  const ForegroundStage stage(grid, {});
  ForegroundMask fg = stage.AllocateOutput();
  stage.Calc(hm, &fg);
  EXPECT_EQ(fg.mask.at<std::uint8_t>(3, 4), 255);
  EXPECT_EQ(fg.mask.at<std::uint8_t>(3, 5), 255);
  EXPECT_EQ(fg.mask.at<std::uint8_t>(3, 6), 0) << "unobserved is background";
  EXPECT_EQ(fg.cells, 2);
}

TEST(ForegroundStage, RejectsANonPositiveThreshold) {
  try {
    ForegroundStage({}, {-0.01});
    FAIL();
  } catch (const std::invalid_argument& e) {
    EXPECT_STREQ(e.what(), "perception config: foreground.min_height_m is -0.01, expected a finite value > 0");
  }
}

}  // namespace
}  // namespace foresight::perception
