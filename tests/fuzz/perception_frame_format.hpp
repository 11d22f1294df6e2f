// fuzz_perception_frame's input layout, shared with the seed generators (make_frame_seeds.cpp,
// make_binary_seeds.py):
//   byte 0  source width - 1 (mod 96)     byte 2  flags (below)
//   byte 1  source height - 1 (mod 96)    byte 3  upscale factor - 1 (mod 10)
//   then the source pixels (zeros past the input's end): depth, then RGB when flagged.
// The frame is the source image scaled up by the factor (nearest neighbour), so that small inputs
// still make frames of the sizes the pipelines are configured for.
#pragma once

#include "foresight/models/camera_model.hpp"
#include "foresight/sim_hil/rgbd_camera.hpp"

#include <array>
#include <cstdint>

namespace foresight::fuzz::perception_frame {

inline constexpr int kMaxSourceSidePx = 96;
inline constexpr int kMaxUpscale = 10;

// Flag bits (byte 2).
inline constexpr std::uint8_t kFloatDepth = 0x01;    // CV_32FC1 metres, one byte a pixel
inline constexpr std::uint8_t kWithRgb = 0x02;       // an RGB image follows the depth
inline constexpr std::uint8_t kNarrowRgb = 0x04;     // the RGB source image one column narrower
inline constexpr std::uint8_t kPipelineMask = 0x18;  // which configured pipeline (kPipelineSizes)
inline constexpr int kPipelineShift = 3;
inline constexpr std::uint8_t kOddCamera = 0x20;    // odd intrinsics from the next 3 bytes
inline constexpr std::uint8_t kSecondFrame = 0x40;  // the frame again, through the same tracks
inline constexpr std::uint8_t kRawDepth = 0x80;     // CV_16UC1 as two little-endian bytes a pixel

// The image sizes the pipelines are configured for, each built once (building one takes seconds
// under the sanitizers): the reference camera (640 x 480), and the reference camera scaled to
// 320 x 240, 96 x 72 and 7 x 5. A frame of another size than its pipeline's must be refused.
struct ImageSize {
  int width_px, height_px;
};
inline constexpr std::array<ImageSize, 4> kPipelineSizes = {{{640, 480}, {320, 240}, {96, 72}, {7, 5}}};

// The reference camera (sim_hil::CameraConfig), its intrinsics scaled to a width x height image
// (the same field of view and pose; 640 x 480 gives the reference camera itself).
inline models::CameraModel ScaledReferenceCamera(int width_px, int height_px) {
  models::CameraModel c = sim_hil::CameraConfig{}.model;
  const double sx = static_cast<double>(width_px) / c.width_px;
  const double sy = static_cast<double>(height_px) / c.height_px;
  c.fx_px *= sx;
  c.fy_px *= sy;
  c.cx_px = (c.cx_px + 0.5) * sx - 0.5;
  c.cy_px = (c.cy_px + 0.5) * sy - 0.5;
  c.width_px = width_px;
  c.height_px = height_px;
  return c;
}

}  // namespace foresight::fuzz::perception_frame
