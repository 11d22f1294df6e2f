// The shared-memory camera link's ring: a writer thread racing the reader, the layout checks,
// frame numbers (a frozen camera's repeats) and Peek. Whole-frame round trips, a lapped reader
// and a restarted bridge are in camera_source_test.cpp.
#include "foresight/perception/shm_camera.hpp"

#include <fcntl.h>
#include <gtest/gtest.h>
#include <sys/mman.h>
#include <unistd.h>

#include <atomic>
#include <cstring>
#include <functional>
#include <thread>

namespace foresight::perception {
namespace {

std::string ErrorOf(const std::function<void()>& f) {
  try {
    f();
  } catch (const CameraError& e) {
    return e.what();
  }
  return "";
}

std::string SegmentName(const char* what) {
  return "/foresight-shm-test-" + std::string(what) + "-" + std::to_string(getpid());
}

models::CameraModel TinyCamera(int width_px, int height_px) {
  models::CameraModel camera;
  camera.width_px = width_px, camera.height_px = height_px;
  camera.fx_px = camera.fy_px = 10.0;
  camera.cx_px = 0.5 * (width_px - 1), camera.cy_px = 0.5 * (height_px - 1);
  return camera;
}

// Frame n's pixels: every depth pixel n, colour bytes from n and their index, so a frame mixed
// from two writes is seen.
struct Images {
  cv::Mat depth, rgb;
};
void Fill(std::uint64_t n, Images* im) {
  im->depth.setTo(cv::Scalar(static_cast<double>(n & 0xffff)));
  for (std::size_t j = 0; j < im->rgb.total() * 3; ++j) im->rgb.data[j] = static_cast<std::uint8_t>(n * 31 + j);
}
bool IsFrame(std::uint64_t n, const CameraFrame& f) {
  if (f.capture_ns != static_cast<std::int64_t>(n) * 1000) return false;
  for (auto it = f.input.depth.begin<std::uint16_t>(); it != f.input.depth.end<std::uint16_t>(); ++it) {
    if (*it != (n & 0xffff)) return false;
  }
  for (std::size_t j = 0; j < f.input.rgb.total() * 3; ++j) {
    if (f.input.rgb.data[j] != static_cast<std::uint8_t>(n * 31 + j)) return false;
  }
  return true;
}

// Pokes a u32 of a segment's header (another release's writer, a corrupt one).
void PokeHeader(const std::string& segment, std::size_t offset, std::uint32_t value) {
  const int fd = shm_open(segment.c_str(), O_RDWR, 0);
  ASSERT_GE(fd, 0);
  void* base = mmap(nullptr, 256, PROT_READ | PROT_WRITE, MAP_SHARED, fd, 0);
  close(fd);
  ASSERT_NE(base, MAP_FAILED);
  std::memcpy(static_cast<std::byte*>(base) + offset, &value, sizeof value);
  munmap(base, 256);
}

TEST(ShmCameraRing, AWriterRacingTheReaderNeverGivesATornOrOlderFrame) {
  constexpr std::uint64_t kFrames = 20'000;
  const models::CameraModel camera = TinyCamera(8, 6);
  for (int slots : {2, 4}) {
    SCOPED_TRACE("slots " + std::to_string(slots));
    ShmCameraWriter writer(SegmentName("race"), camera, true, slots);
    ShmCameraSource source(SegmentName("race"));
    std::atomic<bool> go{false}, written{false};
    std::thread bridge([&] {
      Images im{cv::Mat(6, 8, CV_16UC1), cv::Mat(6, 8, CV_8UC3)};
      while (!go.load(std::memory_order_acquire)) std::this_thread::yield();
      for (std::uint64_t n = 1; n <= kFrames; ++n) {
        Fill(n, &im);
        writer.Write(im.depth, im.rgb, static_cast<std::int64_t>(n) * 1000);
      }
      written.store(true, std::memory_order_release);
    });
    // Grab until the last frame is in: after the writer stops, the next Grab takes it.
    CameraFrame frame;
    std::uint64_t returned = 0, last = 0, torn_frames = 0, out_of_order = 0;
    int grabs_after_end = 0;
    go.store(true, std::memory_order_release);
    while (last != kFrames && grabs_after_end < 10) {
      const bool ended = written.load(std::memory_order_acquire);
      if (source.Grab(&frame)) {
        ++returned;
        if (frame.sequence <= last) ++out_of_order;
        if (!IsFrame(frame.sequence, frame)) ++torn_frames;
        last = frame.sequence;
      }
      if (ended) ++grabs_after_end;
    }
    bridge.join();
    EXPECT_EQ(last, kFrames);
    EXPECT_EQ(torn_frames, 0u);
    EXPECT_EQ(out_of_order, 0u);
    EXPECT_EQ(returned + source.skipped_frames(), last);
    EXPECT_EQ(writer.frames_written(), kFrames);
  }
}

TEST(ShmCameraRing, RefusesAnotherLayoutVersionAndASlotCountOutOfRange) {
  const models::CameraModel camera = TinyCamera(8, 6);
  EXPECT_EQ(ErrorOf([&] { ShmCameraWriter w(SegmentName("slots"), camera, false, 1); }),
            SegmentName("slots") + ": slot count 1 is out of range 2..64");
  EXPECT_EQ(ErrorOf([&] { ShmCameraWriter w(SegmentName("slots"), camera, false, 65); }),
            SegmentName("slots") + ": slot count 65 is out of range 2..64");

  const std::string segment = SegmentName("layout");
  ShmCameraWriter writer(segment, camera, false);
  EXPECT_EQ(writer.slots(), 4);
  PokeHeader(segment, 8, 1);  // a version-1 bridge
  EXPECT_EQ(ErrorOf([&] { ShmCameraSource s(segment); }), "shm:" + segment +
                                                              ": segment layout version 1, this reader reads version 2 "
                                                              "(is the camera bridge from another Foresight release?)");
  PokeHeader(segment, 8, 2);
  PokeHeader(segment, 24, 65);
  EXPECT_EQ(ErrorOf([&] { ShmCameraSource s(segment); }), "shm:" + segment + ": slot count 65 is out of range 2..64");
  PokeHeader(segment, 24, 8);  // more slots than the segment holds
  EXPECT_EQ(ErrorOf([&] { ShmCameraSource s(segment); }),
            "shm:" + segment + ": the segment is 1024 bytes with slots of 192, too small for 8 8x6 frames");
  PokeHeader(segment, 24, 4);
  EXPECT_EQ(ErrorOf([&] { ShmCameraSource s(segment); }), "");
}

TEST(ShmCameraRing, ARepeatedFrameNumberIsNoNewFrame) {
  const models::CameraModel camera = TinyCamera(8, 6);
  ShmCameraWriter writer(SegmentName("frozen"), camera, false, 2);
  ShmCameraSource source(SegmentName("frozen"));
  Images im{cv::Mat(6, 8, CV_16UC1), cv::Mat()};
  CameraFrame frame;
  im.depth.setTo(5);
  writer.Write(im.depth, cv::Mat(), 1'000, 5);
  ASSERT_TRUE(source.Grab(&frame));
  EXPECT_EQ(frame.sequence, 5u);
  EXPECT_EQ(source.skipped_frames(), 4u);  // 1..4 were never handed out
  // The camera freezes: its frame again, twice (both slots), is no new frame.
  im.depth.setTo(6);
  writer.Write(im.depth, cv::Mat(), 2'000, 5);
  writer.Write(im.depth, cv::Mat(), 3'000, 5);
  EXPECT_FALSE(source.Grab(&frame));
  EXPECT_EQ(frame.capture_ns, 1'000);
  EXPECT_EQ(frame.input.depth.at<std::uint16_t>(0, 0), 5);
  EXPECT_EQ(writer.frames_written(), 3u);
  // A number going back is refused; the next one after the repeats is new, nothing skipped.
  EXPECT_EQ(ErrorOf([&] { writer.Write(im.depth, cv::Mat(), 4'000, 4); }),
            SegmentName("frozen") + ": frame number 4 after 5 (numbers start at 1 and never go back)");
  writer.Write(im.depth, cv::Mat(), 4'000);
  ASSERT_TRUE(source.Grab(&frame));
  EXPECT_EQ(frame.sequence, 6u);
  EXPECT_EQ(frame.capture_ns, 4'000);
  EXPECT_EQ(source.skipped_frames(), 4u);
  EXPECT_EQ(source.torn_reads(), 0u);
}

TEST(ShmCameraRing, PeekReportsTheNewestFrameWithoutHandingItOut) {
  const models::CameraModel camera = TinyCamera(7, 5);  // odd sizes: colour starts off a word boundary
  ShmCameraWriter writer(SegmentName("peek"), camera, true, 3);
  ShmCameraSource source(SegmentName("peek"));
  std::int64_t capture_ns = -1;
  std::uint64_t sequence = 99;
  EXPECT_FALSE(source.Peek(&capture_ns, &sequence));  // nothing written yet

  Images im{cv::Mat(5, 7, CV_16UC1), cv::Mat(5, 7, CV_8UC3)};
  for (std::uint64_t n = 1; n <= 2; ++n) {
    Fill(n, &im);
    writer.Write(im.depth, im.rgb, static_cast<std::int64_t>(n) * 1000);
  }
  ASSERT_TRUE(source.Peek(&capture_ns, &sequence));
  EXPECT_EQ(capture_ns, 2'000);
  EXPECT_EQ(sequence, 2u);
  EXPECT_TRUE(source.Peek(nullptr, nullptr));
  // Peeking handed nothing out: Grab still gets frame 2, whole, and Peek still reports it.
  CameraFrame frame;
  ASSERT_TRUE(source.Grab(&frame));
  EXPECT_EQ(frame.sequence, 2u);
  EXPECT_TRUE(IsFrame(2, frame));
  EXPECT_FALSE(source.Grab(&frame));
  ASSERT_TRUE(source.Peek(&capture_ns, &sequence));
  EXPECT_EQ(sequence, 2u);
  // A frozen camera's re-sent frame shows with its new time; Grab gives nothing.
  writer.Write(im.depth, im.rgb, 3'000, 2);
  ASSERT_TRUE(source.Peek(&capture_ns, &sequence));
  EXPECT_EQ(capture_ns, 3'000);
  EXPECT_EQ(sequence, 2u);
  EXPECT_FALSE(source.Grab(&frame));
}

}  // namespace
}  // namespace foresight::perception
