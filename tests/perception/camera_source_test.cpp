// Camera sources: PNG replay with camera.json, and frames through shared memory (the bridge's
// writer and the controller's reader in one process, in turn).
#include "foresight/perception/camera_source.hpp"

#include "foresight/perception/shm_camera.hpp"

#include "alloc_counter.hpp"
#include "frames.hpp"
#include "test_files.hpp"

#include <fcntl.h>
#include <gtest/gtest.h>
#include <sys/mman.h>
#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

namespace foresight::perception {
namespace {

using foresight::testing::TempDir;

namespace fs = std::filesystem;
using test::Block;
using test::Render;

std::string ErrorOf(const std::function<void()>& f) {
  try {
    f();
  } catch (const CameraError& e) {
    return e.what();
  }
  return "";
}

sim_hil::RgbdFrame Scene(double target_x) {
  const sim_hil::RenderBody bodies[] = {Block(models::ShapeClass::kCube, target_x, 0.0, 0.0, test::kBlue),
                                        Block(models::ShapeClass::kCube, 0.55, 0.05, 0.3, test::kOrange)};
  return Render(bodies);
}

void WriteFrame(const fs::path& dir, const std::string& stem, const sim_hil::RgbdFrame& f) {
  cv::Mat bgr;
  cv::cvtColor(f.rgb, bgr, cv::COLOR_RGB2BGR);
  ASSERT_TRUE(cv::imwrite((dir / (stem + "_depth.png")).string(), f.depth));
  ASSERT_TRUE(cv::imwrite((dir / (stem + "_rgb.png")).string(), bgr));
}

void WriteText(const fs::path& file, const std::string& text) { std::ofstream(file) << text; }

bool SamePixels(const cv::Mat& a, const cv::Mat& b) {
  return a.size() == b.size() && a.type() == b.type() && cv::countNonZero(a.reshape(1) != b.reshape(1)) == 0;
}

TEST(CameraJson, RoundTripsAndNamesTheFileAndTheFieldWhenBad) {
  const fs::path dir = TempDir("camera-json");
  const models::CameraModel camera = sim_hil::CameraConfig{}.model;
  WriteText(dir / "camera.json", CameraJson(camera));
  const models::CameraModel back = LoadCameraJson(dir / "camera.json");
  EXPECT_EQ(back.width_px, camera.width_px);
  EXPECT_DOUBLE_EQ(back.fx_px, camera.fx_px);
  EXPECT_TRUE(back.X_WC.isApprox(camera.X_WC));

  WriteText(dir / "bad.json", R"({"width_px": 640, "height_px": 480, "fx_px": "x"})");
  EXPECT_NE(
      ErrorOf([&] { LoadCameraJson(dir / "bad.json"); }).find("bad.json: field 'fx_px' is missing or not a number"),
      std::string::npos);
  WriteText(dir / "zero.json", R"({"width_px": 640, "height_px": 480, "fx_px": 0, "fy_px": 600, "cx_px": 320,
      "cy_px": 240, "depth_unit_m": 0.001, "X_WC": [[1,0,0,0],[0,1,0,0],[0,0,1,0],[0,0,0,1]]})");
  EXPECT_NE(ErrorOf([&] { LoadCameraJson(dir / "zero.json"); }).find("zero.json: camera: fx_px is 0"),
            std::string::npos);
  EXPECT_NE(ErrorOf([&] { LoadCameraJson(dir / "missing.json"); }).find("missing.json: cannot open"),
            std::string::npos);
  fs::remove_all(dir);
}

TEST(ReplayCameraSource, GivesThePairsInOrderThenNothingMore) {
  const fs::path dir = TempDir("replay");
  const sim_hil::RgbdFrame a = Scene(0.45), b = Scene(0.40);
  WriteText(dir / "camera.json", CameraJson(a.camera.model));
  WriteFrame(dir, "000002", b);
  WriteFrame(dir, "000001", a);
  ReplayCameraSource source(dir, ReplayOptions{0, false});
  EXPECT_EQ(source.frame_count(), 2);
  CameraFrame frame;
  ASSERT_TRUE(source.Grab(&frame));
  EXPECT_EQ(frame.sequence, 1u);
  EXPECT_TRUE(SamePixels(frame.input.depth, a.depth));
  EXPECT_TRUE(SamePixels(frame.input.rgb, a.rgb));
  ASSERT_TRUE(source.Grab(&frame));
  EXPECT_TRUE(SamePixels(frame.input.depth, b.depth));
  EXPECT_FALSE(source.Grab(&frame));  // the end: a watchdog downstream reports the silence
  fs::remove_all(dir);
}

TEST(ReplayCameraSource, ErrorsNameTheDirectoryAndTheFile) {
  const fs::path dir = TempDir("replay-bad");
  EXPECT_NE(ErrorOf([&] { ReplayCameraSource s(dir); }).find("camera.json: cannot open camera file"),
            std::string::npos);
  WriteText(dir / "camera.json", CameraJson(sim_hil::CameraConfig{}.model));
  EXPECT_NE(ErrorOf([&] { ReplayCameraSource s(dir); }).find("no frames"), std::string::npos);
  // A colour image where the depth should be: refused when it is read, naming the file.
  cv::imwrite((dir / "000001_depth.png").string(), cv::Mat(480, 640, CV_8UC3, cv::Scalar(1, 2, 3)));
  ReplayCameraSource source(dir, ReplayOptions{0, false});
  CameraFrame frame;
  EXPECT_NE(ErrorOf([&] { source.Grab(&frame); }).find("000001_depth.png: expected a 16-bit single-channel PNG"),
            std::string::npos);
  fs::remove_all(dir);
}

std::string SegmentName(const char* what) {
  return "/foresight-test-" + std::string(what) + "-" + std::to_string(getpid());
}

TEST(ShmCamera, TheReaderGetsTheNewestWholeFrameAndItsCamera) {
  const sim_hil::RgbdFrame a = Scene(0.45), b = Scene(0.40), c = Scene(0.35);
  const models::CameraModel camera = a.camera.model;
  ShmCameraWriter writer(SegmentName("newest"), camera, true);
  ShmCameraSource source(SegmentName("newest"));
  EXPECT_EQ(source.camera().width_px, 640);
  EXPECT_DOUBLE_EQ(source.camera().cx_px, camera.cx_px);
  EXPECT_TRUE(source.camera().X_WC.isApprox(camera.X_WC));
  CameraFrame frame;
  EXPECT_FALSE(source.Grab(&frame));  // nothing written yet

  writer.Write(a.depth, a.rgb, 1'000);
  ASSERT_TRUE(source.Grab(&frame));
  EXPECT_EQ(frame.sequence, 1u);
  EXPECT_EQ(frame.capture_ns, 1'000);
  EXPECT_TRUE(SamePixels(frame.input.depth, a.depth));
  EXPECT_TRUE(SamePixels(frame.input.rgb, a.rgb));
  EXPECT_FALSE(source.Grab(&frame));  // the same frame is not handed over twice

  // Two frames while the reader was busy: it takes the newer, and counts the one it skipped.
  writer.Write(b.depth, b.rgb, 2'000);
  writer.Write(c.depth, c.rgb, 3'000);
  ASSERT_TRUE(source.Grab(&frame));
  EXPECT_EQ(frame.sequence, 3u);
  EXPECT_TRUE(SamePixels(frame.input.depth, c.depth));
  EXPECT_EQ(source.skipped_frames(), 1u);
}

TEST(ShmCamera, AFrameBeingOverwrittenIsNotTaken) {
  const sim_hil::RgbdFrame a = Scene(0.45), b = Scene(0.40);
  ShmCameraWriter writer(SegmentName("torn"), a.camera.model, false);
  ShmCameraSource source(SegmentName("torn"));
  writer.Write(a.depth, cv::Mat(), 1'000);
  // The writer laps a slow reader: it is half-way through overwriting the newest frame's slot.
  writer.StartOverwritingNewestForTest();
  CameraFrame frame;
  EXPECT_FALSE(source.Grab(&frame));
  EXPECT_GT(source.torn_reads(), 0u);
  writer.Write(b.depth, cv::Mat(), 2'000);  // the next frame, whole, in the other slot
  ASSERT_TRUE(source.Grab(&frame));
  EXPECT_EQ(frame.capture_ns, 2'000);
  EXPECT_TRUE(SamePixels(frame.input.depth, b.depth));
  EXPECT_TRUE(frame.input.rgb.empty());  // a depth-only segment
}

TEST(ShmCamera, BadSegmentsAndBadFramesAreNamed) {
  EXPECT_NE(ErrorOf([] { ShmCameraSource s(SegmentName("absent")); }).find("is the camera bridge running?"),
            std::string::npos);
  // A segment that is not ours.
  const std::string other = SegmentName("other");
  const int fd = shm_open(other.c_str(), O_CREAT | O_RDWR, 0600);
  ASSERT_GE(fd, 0);
  ASSERT_EQ(ftruncate(fd, 4096), 0);
  close(fd);
  EXPECT_NE(ErrorOf([&] { ShmCameraSource s(other); }).find("not a Foresight camera segment"), std::string::npos);
  shm_unlink(other.c_str());

  const sim_hil::RgbdFrame a = Scene(0.45);
  ShmCameraWriter writer(SegmentName("size"), a.camera.model, true);
  const cv::Mat small(240, 320, CV_16UC1, cv::Scalar(0));
  EXPECT_NE(
      ErrorOf([&] { writer.Write(small, a.rgb, 0); }).find("depth must be a continuous CV_16UC1 image of 640x480"),
      std::string::npos);
}

TEST(ShmCamera, ABridgeThatStartsAgainIsPickedUp) {
  const sim_hil::RgbdFrame a = Scene(0.45), b = Scene(0.40);
  const std::string name = SegmentName("restart");
  auto writer = std::make_unique<ShmCameraWriter>(name, a.camera.model, true);
  ShmCameraSource source(name);
  writer->Write(a.depth, a.rgb, 1'000);
  CameraFrame frame;
  ASSERT_TRUE(source.Grab(&frame));
  writer.reset();  // the bridge dies: no new frame
  EXPECT_FALSE(source.Grab(&frame));
  writer = std::make_unique<ShmCameraWriter>(name, a.camera.model, true);
  writer->Write(b.depth, b.rgb, 2'000);
  // The reader looks for a new segment at most once a second when nothing comes.
  bool got = false;
  for (int i = 0; i < 300 && !got; ++i) {
    got = source.Grab(&frame);
    if (!got) usleep(10'000);
  }
  ASSERT_TRUE(got);
  EXPECT_EQ(frame.capture_ns, 2'000);
  EXPECT_TRUE(SamePixels(frame.input.depth, b.depth));
}

TEST(ShmCamera, GrabAllocatesNothingAfterTheFirstFrame) {
  const sim_hil::RgbdFrame a = Scene(0.45);
  ShmCameraWriter writer(SegmentName("alloc"), a.camera.model, true);
  ShmCameraSource source(SegmentName("alloc"));
  CameraFrame frame;
  writer.Write(a.depth, a.rgb, 1);
  ASSERT_TRUE(source.Grab(&frame));
  const testing::AllocationGuard guard;
  for (int i = 2; i < 10; ++i) {
    writer.Write(a.depth, a.rgb, i);
    ASSERT_TRUE(source.Grab(&frame));
  }
  EXPECT_EQ(guard.count(), 0u);
}

}  // namespace
}  // namespace foresight::perception
