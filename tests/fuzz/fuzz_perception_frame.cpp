// Depth and colour frames of odd sizes and values into the perception pipeline
// (perception/pipeline.hpp, rgbd_input.hpp) with the reference camera (sim_hil::CameraConfig:
// 640 x 480, 0.8 m above the workspace). The input (perception_frame_format.hpp) is a source
// image of 1..96 x 1..96 pixels, scaled up 1..10 times into the frame: depth as CV_16UC1 (two raw
// bytes a pixel, or one byte a pixel as 600 mm + 2 mm a step) or CV_32FC1 metres (one byte a
// pixel: 0 none, 254 inf, 255 NaN, else 0.6 m + 1 mm a step), optionally RGB of the depth's size
// or narrower; the frame's camera is the reference one scaled to the frame (or given odd
// intrinsics). One of four pipelines takes it (the reference camera, or it scaled to 320 x 240,
// 96 x 72, 7 x 5): a frame of another size than its pipeline's must be refused as invalid input.
// A pipeline that refuses its configuration throws std::invalid_argument (documented); a frame
// is answered by an Observation whose status says whether it was usable, never by a crash.
#include "fuzz_support.hpp"
#include "fuzz_targets.hpp"
#include "perception_frame_format.hpp"

#include "foresight/perception/pipeline.hpp"

#include <opencv2/imgproc.hpp>

#include <array>
#include <limits>
#include <memory>
#include <stdexcept>

namespace foresight::fuzz::perception_frame {
namespace {

struct FrameSpec {
  int width_px = 1, height_px = 1;  // of the source image
  int upscale = 1;
  std::uint8_t flags = 0;
  bool Has(std::uint8_t flag) const { return (flags & flag) != 0; }
};

// The observer of one configured pipeline, built on first use and kept; tracks are forgotten
// before each input so that inputs stay independent.
perception::PerceptionObserver& ObserverFor(std::size_t pipeline) {
  static std::array<std::unique_ptr<perception::PerceptionObserver>, kPipelineSizes.size()> observers;
  std::unique_ptr<perception::PerceptionObserver>& observer = observers[pipeline];
  if (!observer) {
    perception::PerceptionConfig config;
    config.camera = ScaledReferenceCamera(kPipelineSizes[pipeline].width_px, kPipelineSizes[pipeline].height_px);
    observer = std::make_unique<perception::PerceptionObserver>(config);
  }
  observer->ForgetTracks();
  return *observer;
}

float FloatDepth_m(std::uint8_t b) {
  if (b == 0) return 0.0f;
  if (b == 254) return std::numeric_limits<float>::infinity();
  if (b == 255) return std::numeric_limits<float>::quiet_NaN();
  return 0.6f + 0.001f * static_cast<float>(b);
}

cv::Mat SourceDepth(const FrameSpec& spec, ByteStream& in) {
  if (spec.Has(kFloatDepth)) {
    cv::Mat depth(spec.height_px, spec.width_px, CV_32FC1);
    for (int y = 0; y < spec.height_px; ++y) {
      for (int x = 0; x < spec.width_px; ++x) depth.at<float>(y, x) = FloatDepth_m(in.U8());
    }
    return depth;
  }
  cv::Mat depth(spec.height_px, spec.width_px, CV_16UC1);
  for (int y = 0; y < spec.height_px; ++y) {
    for (int x = 0; x < spec.width_px; ++x) {
      depth.at<std::uint16_t>(y, x) = spec.Has(kRawDepth) ? in.U16() : static_cast<std::uint16_t>(600 + 2 * in.U8());
    }
  }
  return depth;
}

cv::Mat SourceRgb(const FrameSpec& spec, ByteStream& in) {
  const int width_px = spec.Has(kNarrowRgb) ? spec.width_px - 1 : spec.width_px;
  if (!spec.Has(kWithRgb) || width_px <= 0) return {};
  cv::Mat rgb(spec.height_px, width_px, CV_8UC3);
  for (int y = 0; y < spec.height_px; ++y) {
    for (int x = 0; x < width_px; ++x) {
      const std::uint8_t r = in.U8(), g = in.U8(), b = in.U8();  // in this order, whatever the compiler
      rgb.at<cv::Vec3b>(y, x) = cv::Vec3b(r, g, b);
    }
  }
  return rgb;
}

// The source image scaled up by whole pixels (nearest neighbour keeps the values as they are).
cv::Mat Upscale(const cv::Mat& source, int factor) {
  if (source.empty() || factor == 1) return source;
  cv::Mat frame;
  cv::resize(source, frame, cv::Size(source.cols * factor, source.rows * factor), 0, 0, cv::INTER_NEAREST);
  return frame;
}

// Odd intrinsics for the frame's camera: zero, negative, tiny, huge or non-finite values.
void MakeCameraOdd(models::CameraModel& c, ByteStream& in) {
  constexpr std::array<double, 8> kOdd = {
      0.0, -1.0, 1e-9, 1e12, std::numeric_limits<double>::infinity(), std::numeric_limits<double>::quiet_NaN(),
      1.0, 1e4};
  c.fx_px = kOdd[in.U8() % kOdd.size()];
  c.cy_px = kOdd[in.U8() % kOdd.size()];
  c.depth_unit_m = kOdd[in.U8() % kOdd.size()] * 1e-3;
}

// What the pipeline documents of every observation it returns.
void CheckObservation(const perception::Observation& o, bool must_be_invalid) {
  if (must_be_invalid && o.status != perception::FrameStatus::kInvalidInput) {
    Finding("perception: a frame of the wrong size was not refused as invalid input");
  }
  if (o.status == perception::FrameStatus::kInvalidInput && (o.world.state.num_objects != 0 || o.message.empty())) {
    Finding("perception: invalid input with objects or without a message");
  }
  if (o.num_objects < 0 || o.num_objects > models::kMaxObjects) Finding("perception: object count out of range");
  const int target = o.world.scene.target;
  if (o.target_status == perception::TargetStatus::kFound ? (target < 0 || target >= o.world.state.num_objects)
                                                          : target != -1) {
    Finding("perception: target index does not match the target status");
  }
}

// One input through one pipeline (the layout: perception_frame_format.hpp).
int Run(const std::uint8_t* data, std::size_t size) {
  ByteStream in(data, size);
  FrameSpec spec;
  spec.width_px = 1 + in.U8() % kMaxSourceSidePx;
  spec.height_px = 1 + in.U8() % kMaxSourceSidePx;
  spec.flags = in.U8();
  spec.upscale = 1 + in.U8() % kMaxUpscale;
  const int frame_width_px = spec.width_px * spec.upscale, frame_height_px = spec.height_px * spec.upscale;
  perception::RgbdInput input;
  input.camera = ScaledReferenceCamera(frame_width_px, frame_height_px);
  if (spec.Has(kOddCamera)) MakeCameraOdd(input.camera, in);
  input.depth = Upscale(SourceDepth(spec, in), spec.upscale);
  input.rgb = Upscale(SourceRgb(spec, in), spec.upscale);
  const auto pipeline = static_cast<std::size_t>((spec.flags & kPipelineMask) >> kPipelineShift);
  perception::PerceptionObserver* observer = nullptr;
  try {
    observer = &ObserverFor(pipeline);
  } catch (const std::invalid_argument&) {
    return 0;  // the configuration refused with the documented error
  }
  const ImageSize configured = kPipelineSizes[pipeline];
  const bool must_be_invalid = configured.width_px != frame_width_px || configured.height_px != frame_height_px;
  CheckObservation(observer->Observe(input), must_be_invalid);
  if (spec.Has(kSecondFrame)) CheckObservation(observer->Observe(input), must_be_invalid);
  return 0;
}

}  // namespace
}  // namespace foresight::fuzz::perception_frame

namespace foresight::fuzz {

int FuzzPerceptionFrame(const std::uint8_t* data, std::size_t size) { return perception_frame::Run(data, size); }

}  // namespace foresight::fuzz
