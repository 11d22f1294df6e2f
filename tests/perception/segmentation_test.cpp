#include "foresight/perception/segmentation.hpp"

#include <gtest/gtest.h>

#include <vector>

#include "foresight/perception/pipeline.hpp"
#include "frames.hpp"

namespace foresight::perception {
namespace {

using models::ShapeClass;

// Runs the stages up to segmentation with the given method.
struct Segmented {
  PerceptionConfig config;
  PerceptionPipeline pipeline;
  PerceptionContext context;
  Observation observation;

  explicit Segmented(SegmentationMethod method, bool split = false)
      : config(Config(method, split)),
        pipeline(config),
        context(pipeline.AllocateContext()),
        observation(pipeline.AllocateObservation()) {}
  static PerceptionConfig Config(SegmentationMethod method, bool split) {
    PerceptionConfig c;
    c.segmentation.method = method;
    c.split_watershed = c.split_gap_line = split;
    c.segmentation.seam_half_length_cells = 0;  // the splitters' tests start from touching objects as one
    return c;
  }
  const Segmentation& Run(const sim_hil::RgbdFrame& frame) {
    pipeline.Perceive(test::Input(frame), {}, &context, &observation);
    return context.segmentation;
  }
};

// Centroid of some cells in world coordinates.
models::Vec2 Centroid(std::span<const std::int32_t> cells) {
  const models::HeightmapGrid grid;
  models::Vec2 c = models::Vec2::Zero();
  for (std::int32_t k : cells) c += grid.CellToWorld(k / grid.cols, k % grid.cols);
  return c / static_cast<double>(cells.size());
}

TEST(SegmentationStage, SeparatesTwoTouchingBlocksByColour) {
  // Two cubes face to face, 1 mm apart: one blob in depth, two colours.
  const std::vector<sim_hil::RenderBody> bodies = {test::Block(ShapeClass::kCube, 0.50, 0.0, 0.0, test::kOrange),
                                                   test::Block(ShapeClass::kCube, 0.546, 0.0, 0.0, test::kGreen)};
  const sim_hil::RgbdFrame frame = test::Render(bodies, true, 5);
  Segmented connected(SegmentationMethod::kConnected);
  EXPECT_EQ(connected.Run(frame).num_instances, 1) << "depth alone sees one blob";
  Segmented colour(SegmentationMethod::kColour);
  const Segmentation& seg = colour.Run(frame);
  ASSERT_EQ(seg.num_instances, 2);
  for (int i = 0; i < 2; ++i) {
    const models::Vec2 c = Centroid(seg.InstanceCells(i));
    const double expected_x = c.x() < 0.523 ? 0.50 : 0.546;
    EXPECT_NEAR(c.x(), expected_x, 0.002);
    EXPECT_NEAR(c.y(), 0.0, 0.002);
    EXPECT_NEAR(static_cast<double>(seg.InstanceCells(i).size()) * 4e-6, 0.045 * 0.045, 0.15 * 0.045 * 0.045);
  }
}

TEST(SegmentationStage, NoiseAndHolesOnAnEmptyTableMakeNoInstance) {
  const sim_hil::RgbdFrame frame = test::Render({}, true, 11);
  Segmented s(SegmentationMethod::kColour);
  EXPECT_EQ(s.Run(frame).num_instances, 0);
}

TEST(WatershedSplitter, SplitsTwoSameColouredDiscsAtTheirNeck) {
  const std::vector<sim_hil::RenderBody> bodies = {test::Block(ShapeClass::kCylinder, 0.50, 0.0, 0.0, test::kGreen),
                                                   test::Block(ShapeClass::kCylinder, 0.5445, 0.0, 0.0, test::kGreen)};
  Segmented s(SegmentationMethod::kColour);
  const Segmentation& seg = s.Run(test::Render(bodies));
  ASSERT_EQ(seg.num_instances, 1) << "touching, one colour: one instance before splitting";
  const WatershedSplitter splitter({});
  WatershedSplitter::Scratch scratch = splitter.AllocateScratch();
  std::vector<std::int32_t> cells(seg.cells.size()), offsets(5);
  ASSERT_EQ(splitter.Split(seg.InstanceCells(0), 0.5, 4, 40, &scratch, cells, offsets), 2);
  for (int p = 0; p < 2; ++p) {
    const std::span<const std::int32_t> piece(
        cells.data() + offsets[static_cast<std::size_t>(p)],
        static_cast<std::size_t>(offsets[static_cast<std::size_t>(p) + 1] - offsets[static_cast<std::size_t>(p)]));
    const models::Vec2 c = Centroid(piece);
    EXPECT_NEAR(c.x(), c.x() < 0.522 ? 0.50 : 0.5445, 0.002);
    EXPECT_NEAR(c.y(), 0.0, 0.001);
  }
  // A single disc has no neck: no split.
  const std::vector<sim_hil::RenderBody> one = {bodies[0]};
  Segmented s1(SegmentationMethod::kColour);
  EXPECT_EQ(splitter.Split(s1.Run(test::Render(one)).InstanceCells(0), 0.5, 4, 40, &scratch, cells, offsets), 1);
}

TEST(GapLineSplitter, CutsAlongTheGapBetweenTwoSameColouredBlocks) {
  // A rect and a cube end to end, 1.5 mm apart, one colour: a 135 x 45 mm bar without a neck.
  // The gap is under the camera (x = 0.5), where the camera sees into it; far off-axis the
  // blocks' faces hide a gap this narrow.
  const std::vector<sim_hil::RenderBody> bodies = {
      test::Block(ShapeClass::kRect, 0.455, 0.0, 0.5 * models::kPi, test::kYellow),
      test::Block(ShapeClass::kCube, 0.524, 0.0, 0.0, test::kYellow)};
  Segmented s(SegmentationMethod::kColour);
  const Segmentation& seg = s.Run(test::Render(bodies, true, 3));
  std::vector<std::int32_t> all;
  for (int i = 0; i < seg.num_instances; ++i)
    all.insert(all.end(), seg.InstanceCells(i).begin(), seg.InstanceCells(i).end());
  const GapLineSplitter splitter({}, 0.02);
  GapLineSplitter::Scratch scratch = splitter.AllocateScratch();
  std::vector<std::int32_t> cells(all.size()), offsets(3);
  ASSERT_EQ(splitter.Split(all, s.context.heightmap, 0.5, 40, &scratch, cells, offsets), 2);
  const models::Vec2 a = Centroid({cells.data(), static_cast<std::size_t>(offsets[1])});
  const models::Vec2 b = Centroid({cells.data() + offsets[1], static_cast<std::size_t>(offsets[2] - offsets[1])});
  EXPECT_NEAR(std::min(a.x(), b.x()), 0.455, 0.002);
  EXPECT_NEAR(std::max(a.x(), b.x()), 0.524, 0.002);
  // A solid bar of the same size sees no gap.
  const std::vector<sim_hil::RenderBody> bar = {test::Prism(
      models::Footprint(models::ConvexPolygon::Box({0, 0}, 0.06825, 0.0225)), 0.045, 0.47825, 0.0, 0.0, test::kYellow)};
  Segmented s2(SegmentationMethod::kColour);
  const Segmentation& seg2 = s2.Run(test::Render(bar, true, 3));
  ASSERT_EQ(seg2.num_instances, 1);
  EXPECT_EQ(splitter.Split(seg2.InstanceCells(0), s2.context.heightmap, 0.5, 40, &scratch, cells, offsets), 1);
}

TEST(SegmentationStage, RejectsABadTolerance) {
  SegmentationConfig c;
  c.chroma_tolerance = 0.0;
  try {
    SegmentationStage({}, c);
    FAIL();
  } catch (const std::invalid_argument& e) {
    EXPECT_STREQ(e.what(), "perception config: segmentation.chroma_tolerance is 0, expected in (0, 1)");
  }
}

}  // namespace
}  // namespace foresight::perception
