#include "foresight/perception/overlay.hpp"

#include <gtest/gtest.h>

#include <vector>

#include "frames.hpp"

namespace foresight::perception {
namespace {

int WhitePixels(const cv::Mat& rgb) {
  int n = 0;
  for (int v = 40; v < rgb.rows; ++v) {  // below the status text
    for (int u = 0; u < rgb.cols; ++u) n += rgb.at<cv::Vec3b>(v, u) == cv::Vec3b(255, 255, 255) ? 1 : 0;
  }
  return n;
}

TEST(DrawObservation, OutlinesTheTargetInWhiteOverTheColourImage) {
  const std::vector<sim_hil::RenderBody> bodies = {
      test::Block(models::ShapeClass::kCube, 0.5, 0.0, 0.3, test::kBlue),
      test::Block(models::ShapeClass::kRect, 0.57, 0.0, 0.0, test::kGreen)};
  const RgbdInput in = test::Input(test::Render(bodies));
  PerceptionObserver observer;
  const Observation& obs = observer.Observe(in);
  ASSERT_EQ(obs.target_status, TargetStatus::kFound);
  const cv::Mat image = DrawObservation(in, obs);
  EXPECT_EQ(image.type(), CV_8UC3);
  EXPECT_EQ(image.size(), in.rgb.size());
  EXPECT_GT(WhitePixels(image), 4 * 45) << "a 45 mm square outline at about 0.8 px/mm";
  EXPECT_EQ(WhitePixels(in.rgb), 0);
  // Without a colour image the depth is drawn; an invalid frame still gives a picture.
  RgbdInput depth_only = in;
  depth_only.rgb = cv::Mat();
  EXPECT_EQ(DrawObservation(depth_only, observer.Observe(depth_only)).size(), in.rgb.size());
  RgbdInput none = in;
  none.depth = cv::Mat();
  none.rgb = cv::Mat();
  EXPECT_EQ(DrawObservation(none, observer.Observe(none)).size(), in.rgb.size());
}

TEST(DrawInstances, ShowsTheTopDownGrid) {
  PerceptionObserver observer;
  const std::vector<sim_hil::RenderBody> cube = {test::Block(models::ShapeClass::kCube, 0.5, 0.0, 0.0, test::kGreen)};
  observer.Observe(test::Input(test::Render(cube)));
  const cv::Mat image = DrawInstances(observer.context());
  EXPECT_EQ(image.rows, 224);
  EXPECT_EQ(image.cols, 224);
  // The cube's centre cell is tinted, so it differs from the cube's own colour.
  EXPECT_NE(image.at<cv::Vec3b>(112, 112), observer.context().heightmap.rgb.at<cv::Vec3b>(112, 112));
}

}  // namespace
}  // namespace foresight::perception
