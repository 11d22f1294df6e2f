// Flush neighbours of one colour and height: two cubes end to end fit a rect, two half-cubes side
// by side fit a cube. With FlushNeighbourSplitting the seam between them must split the reading;
// a real rect or cube must stay one object.
#include <gtest/gtest.h>

#include <cmath>
#include <vector>

#include "foresight/perception/composite.hpp"
#include "frames.hpp"
#include "perceiver.hpp"

namespace foresight::perception {
namespace {

using models::ShapeClass;

constexpr double kGap_m = 0.001;  // 1 mm: as a real pack of cut blocks stands

// Blocks of `shape` in a row along the direction `yaw` (their own x axis), `pitch_m` apart
// centre to centre, the row centred at (0.52, 0.02).
std::vector<sim_hil::RenderBody> Row(ShapeClass shape, int count, double pitch_m, double yaw) {
  std::vector<sim_hil::RenderBody> bodies;
  for (int i = 0; i < count; ++i) {
    const double t = (i - 0.5 * (count - 1)) * pitch_m;
    bodies.push_back(test::Block(shape, 0.52 + t * std::cos(yaw), 0.02 + t * std::sin(yaw), yaw, test::kOrange));
  }
  return bodies;
}

// The classes perceived in a noisy frame of `bodies`.
std::vector<ShapeClass> Perceive(const std::vector<sim_hil::RenderBody>& bodies, std::uint64_t seed) {
  test::Perceiver p(FlushNeighbourSplitting());
  const Observation& obs = p.Run(test::Input(test::Render(bodies, true, seed)));
  std::vector<ShapeClass> classes;
  for (int i = 0; i < obs.num_objects; ++i) classes.push_back(obs.objects[static_cast<std::size_t>(i)].fit.shape_class);
  return classes;
}

// The simulated camera takes one point sample per pixel (1.2 mm apart on the tops): a gap
// narrower than a pixel that runs along a pixel column (yaw 0 here) can fall between the samples
// over its whole length, and then nothing in the frame shows it. Across the pixel grid the
// samples cross the gap; these yaws are.
const std::vector<double> kYaws = {0.35, 0.8, 1.3};

TEST(FlushNeighbours, TwoFlushCubesOfOneColourAreTwoCubes) {
  // Cubes are 45 mm along x: end to end 0.5 mm apart they would fit a 45 x 90 rect.
  for (std::size_t k = 0; k < kYaws.size(); ++k) {
    const std::vector<ShapeClass> seen = Perceive(Row(ShapeClass::kCube, 2, 0.045 + kGap_m, kYaws[k]), 11 + k);
    EXPECT_EQ(seen, (std::vector<ShapeClass>{ShapeClass::kCube, ShapeClass::kCube})) << "yaw " << kYaws[k];
  }
}

TEST(FlushNeighbours, ARealRectStaysOneRect) {
  for (std::size_t k = 0; k < kYaws.size(); ++k) {
    // The rect's long side is its body y: turned a quarter turn it lies where the two cubes did.
    const std::vector<ShapeClass> seen = Perceive(Row(ShapeClass::kRect, 1, 0.0, kYaws[k] + 0.5 * models::kPi), 11 + k);
    EXPECT_EQ(seen, std::vector<ShapeClass>{ShapeClass::kRect}) << "yaw " << kYaws[k];
  }
}

TEST(FlushNeighbours, TwoFlushHalfCubesAreTwoAndARealCubeStaysOne) {
  // Half-cubes are 22.5 mm along x: side by side they would fit a 45 mm cube.
  for (std::size_t k = 0; k < kYaws.size(); ++k) {
    const std::vector<ShapeClass> two = Perceive(Row(ShapeClass::kHalfCube, 2, 0.0225 + kGap_m, kYaws[k]), 21 + k);
    EXPECT_EQ(two, (std::vector<ShapeClass>{ShapeClass::kHalfCube, ShapeClass::kHalfCube})) << "yaw " << kYaws[k];
    const std::vector<ShapeClass> one = Perceive(Row(ShapeClass::kCube, 1, 0.0, kYaws[k]), 21 + k);
    EXPECT_EQ(one, std::vector<ShapeClass>{ShapeClass::kCube}) << "yaw " << kYaws[k];
  }
}

TEST(FlushNeighbours, ThreeFlushCubesInARowAreThree) {
  for (std::size_t k = 0; k < kYaws.size(); ++k) {
    EXPECT_EQ(Perceive(Row(ShapeClass::kCube, 3, 0.045 + kGap_m, kYaws[k]), 31 + k).size(), 3u) << "yaw " << kYaws[k];
  }
}

// The seam reading on a hand-made evidence map: a rect at the grid's centre with gap cells along
// its middle (body y = 0) has its composite seam seen, with no evidence on the control lines.
TEST(CompositeSeam, ReadsTheEvidenceAlongTheSeamAgainstTheParts) {
  const models::HeightmapGrid grid;
  std::vector<std::uint8_t> gap(static_cast<std::size_t>(grid.rows * grid.cols), 0);
  const models::Pose2 X_WO{0.5, 0.0, 0.0};
  for (double x = -0.02; x <= 0.02; x += 0.001) {
    const models::Vec2 p = X_WO.Apply({x, 0.0});
    const auto r = static_cast<int>(std::lround((p.x() - grid.workspace.x_min_m) / grid.resolution_m));
    const auto c = static_cast<int>(std::lround((p.y() - grid.workspace.y_min_m) / grid.resolution_m));
    gap[static_cast<std::size_t>(r * grid.cols + c)] = 1;
  }
  const CompositeSeam seam = BestCompositeSeam(ShapeClass::kRect, X_WO, grid, gap.data());
  EXPECT_EQ(seam.part, ShapeClass::kCube);
  EXPECT_NEAR(seam.evidence, 1.0, 1e-9);
  EXPECT_EQ(seam.control, 0.0);
  EXPECT_NEAR(std::abs(seam.normal_W.y()), 1.0, 1e-9);  // across the seam: along the rect's long side
  // Cells marked 2 (on a seam by the segmentation's line test) are not evidence of their own.
  for (std::uint8_t& g : gap) g = g == 1 ? 2 : 0;
  EXPECT_EQ(BestCompositeSeam(ShapeClass::kRect, X_WO, grid, gap.data()).evidence, 0.0);
  // Classes without a composite reading.
  EXPECT_EQ(BestCompositeSeam(ShapeClass::kTriangle, X_WO, grid, gap.data()).whole, ShapeClass::kUnknown);
}

}  // namespace
}  // namespace foresight::perception
