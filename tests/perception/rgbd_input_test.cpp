#include "foresight/perception/rgbd_input.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <string>

namespace foresight::perception {
namespace {

RgbdInput GoodFrame() {
  RgbdInput in;
  in.depth = cv::Mat(480, 640, CV_16UC1, cv::Scalar(800));
  in.rgb = cv::Mat(480, 640, CV_8UC3, cv::Scalar(10, 20, 30));
  in.camera.X_WC.translation() = Eigen::Vector3d(0.5, 0.0, 0.8);
  return in;
}

std::string Problem(const RgbdInput& in) {
  Message m;
  EXPECT_FALSE(CheckFrame(in, 640, 480, &m));
  return std::string(m.view());
}

TEST(CheckFrame, AcceptsAGoodFrameAndAMissingColourImage) {
  Message m;
  RgbdInput in = GoodFrame();
  EXPECT_TRUE(CheckFrame(in, 640, 480, &m));
  in.rgb = cv::Mat();
  EXPECT_TRUE(CheckFrame(in, 640, 480, &m));
  in.depth = cv::Mat(480, 640, CV_32FC1, cv::Scalar(std::numeric_limits<float>::quiet_NaN()));
  EXPECT_TRUE(CheckFrame(in, 640, 480, &m)) << "NaN pixels are holes, not a bad frame";
  EXPECT_TRUE(m.empty());
}

TEST(CheckFrame, NamesEachBadImage) {
  RgbdInput in = GoodFrame();
  in.depth = cv::Mat();
  EXPECT_EQ(Problem(in), "depth: image is empty (missing frame)");
  in = GoodFrame();
  in.depth = cv::Mat(480, 640, CV_8UC1);
  EXPECT_EQ(Problem(in), "depth: type is 8UC1, expected 16UC1 (Z16 counts) or 32FC1 (metres)");
  in = GoodFrame();
  in.depth = cv::Mat(240, 320, CV_16UC1);
  EXPECT_EQ(Problem(in), "depth: size is 320x240, expected 640x480 (configured camera)");
  in = GoodFrame();
  in.rgb = cv::Mat(480, 640, CV_8UC4);
  EXPECT_EQ(Problem(in), "rgb: type is 8UC4, expected 8UC3 (R, G, B)");
  in = GoodFrame();
  in.rgb = cv::Mat(240, 320, CV_8UC3);
  EXPECT_EQ(Problem(in), "rgb: size is 320x240, expected 640x480 (the depth image's)");
  in = GoodFrame();
  in.camera.width_px = 320;
  EXPECT_EQ(Problem(in), "camera: image size is 320x480, expected 640x480 (configured camera)");
}

TEST(CheckCamera, NamesTheBadField) {
  auto problem = [](const models::CameraModel& c) {
    Message m;
    EXPECT_FALSE(CheckCamera(c, &m));
    return std::string(m.view());
  };
  models::CameraModel c;
  c.fx_px = std::nan("");
  EXPECT_EQ(problem(c), "camera: fx_px is nan, expected a finite value > 0");
  c = {};
  c.fy_px = -615.0;
  EXPECT_EQ(problem(c), "camera: fy_px is -615, expected a finite value > 0");
  c = {};
  c.cy_px = std::numeric_limits<double>::infinity();
  EXPECT_EQ(problem(c), "camera: cy_px is inf, expected a finite value");
  c = {};
  c.depth_unit_m = 0.0;
  EXPECT_EQ(problem(c), "camera: depth_unit_m is 0, expected a finite value > 0");
  c = {};
  c.height_px = 0;
  EXPECT_EQ(problem(c), "camera: image size is 640x0, expected a positive width and height");
  c = {};
  c.X_WC.translation().x() = std::nan("");
  EXPECT_EQ(problem(c), "camera: X_WC is not a finite rigid transform (NaN or inf)");
  c = {};
  c.X_WC.linear() *= 2.0;
  EXPECT_EQ(problem(c),
            "camera: X_WC is not a finite rigid transform (rotation part not orthonormal with determinant +1)");
  c = {};
  c.X_WC.linear() = Eigen::Vector3d(1.0, 1.0, -1.0).asDiagonal();  // a reflection
  EXPECT_EQ(problem(c),
            "camera: X_WC is not a finite rigid transform (rotation part not orthonormal with determinant +1)");
}

TEST(Message, CutsLongTextWithoutOverflow) {
  Message m;
  const std::string long_text(1000, 'x');
  m.Set("%s", long_text.c_str());
  EXPECT_EQ(m.view().size(), 239u);
  m.Clear();
  EXPECT_TRUE(m.empty());
}

}  // namespace
}  // namespace foresight::perception
