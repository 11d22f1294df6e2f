#include "foresight/perception/heightmap.hpp"

#include <gtest/gtest.h>

#include <cmath>

namespace foresight::perception {
namespace {

// A cloud of hand-placed points (pixel indices into a 4 x 1 colour image).
struct Points {
  PointCloud cloud;
  void Add(const models::Vec2& p, double z, int pixel) {
    cloud.x_m.push_back(static_cast<float>(p.x()));
    cloud.y_m.push_back(static_cast<float>(p.y()));
    cloud.z_m.push_back(static_cast<float>(z));
    cloud.pixel.push_back(pixel);
    cloud.size = static_cast<int>(cloud.x_m.size());
  }
};

TEST(HeightmapStage, BinsPointsIntoThePublishedGridAndKeepsTheTopsColour) {
  const models::HeightmapGrid grid;
  const HeightmapStage stage(grid, {});
  Heightmap hm = stage.AllocateOutput();
  cv::Mat rgb(1, 4, CV_8UC3);
  rgb.at<cv::Vec3b>(0, 0) = {200, 10, 10};
  rgb.at<cv::Vec3b>(0, 1) = {10, 200, 10};
  Points pts;
  // Cell (10, 20) is centred at x = 0.276 + 0.02, y = -0.224 + 0.04; both points are within it.
  pts.Add(grid.CellToWorld(10, 20) + models::Vec2(0.0009, -0.0009), 0.045, 0);
  pts.Add(grid.CellToWorld(10, 20) + models::Vec2(-0.0009, 0.0009), 0.001, 1);
  HeightmapStage::Scratch scratch = stage.AllocateScratch();
  stage.Calc(pts.cloud, rgb, &scratch, &hm);
  EXPECT_FLOAT_EQ(hm.height_m.at<float>(10, 20), 0.045f);
  EXPECT_FLOAT_EQ(hm.low_m.at<float>(10, 20), 0.001f);
  EXPECT_EQ(hm.count.at<std::uint8_t>(10, 20), 2);
  EXPECT_EQ(hm.rgb.at<cv::Vec3b>(10, 20), cv::Vec3b(200, 10, 10));
  EXPECT_TRUE(std::isnan(hm.height_m.at<float>(10, 21)));
  EXPECT_EQ(hm.observed_cells, 1);
}

TEST(HeightmapStage, FillsAHoleInsideASurfaceButNotBesideIt) {
  const models::HeightmapGrid grid;
  const HeightmapStage stage(grid, {});
  Heightmap hm = stage.AllocateOutput();
  Points pts;
  // A 5 x 5 patch at 45 mm with its centre cell missing, and a table row next to it.
  for (int r = 50; r < 55; ++r) {
    for (int c = 60; c < 65; ++c) {
      if (r != 52 || c != 62) pts.Add(grid.CellToWorld(r, c), 0.045, 0);
    }
  }
  for (int c = 60; c < 65; ++c) pts.Add(grid.CellToWorld(56, c), 0.0, 0);
  HeightmapStage::Scratch scratch = stage.AllocateScratch();
  stage.Calc(pts.cloud, cv::Mat(), &scratch, &hm);
  EXPECT_FLOAT_EQ(hm.height_m.at<float>(52, 62), 0.045f);
  EXPECT_EQ(hm.count.at<std::uint8_t>(52, 62), 0) << "filled, not observed";
  // Row 55 lies between the patch and the table: 3 + 3 observed neighbours, the lower median
  // sides with the table.
  EXPECT_FLOAT_EQ(hm.height_m.at<float>(55, 62), 0.0f);
  // Far from everything: unobserved.
  EXPECT_TRUE(std::isnan(hm.height_m.at<float>(100, 100)));
  EXPECT_EQ(hm.filled_cells, 1 + 3);  // the hole and the middle three of row 55
}

TEST(HeightmapStage, RejectsABadGrid) {
  models::HeightmapGrid grid;
  grid.resolution_m = 0.0;
  try {
    HeightmapStage(grid, {});
    FAIL();
  } catch (const std::invalid_argument& e) {
    EXPECT_STREQ(e.what(), "perception config: grid.resolution_m is 0, expected a finite value > 0");
  }
  EXPECT_THROW(HeightmapStage({}, {0}), std::invalid_argument);
}

}  // namespace
}  // namespace foresight::perception
