// Writes fuzz_perception_frame's rendered seeds (run once; the output is committed under
// tests/fuzz/corpus/fuzz_perception_frame/): published scenes rendered by the reference camera
// scaled to 64 x 48, in the layout of perception_frame_format.hpp with the upscale factor that
// makes them the size of the pipeline they are for.
//   fuzz_make_frame_seeds SOURCE_DIR OUT_DIR
#include "perception_frame_format.hpp"

#include "foresight/sim_hil/scenario.hpp"
#include "foresight/sim_hil/scene_view.hpp"

#include <Eigen/Geometry>

#include <algorithm>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <string>
#include <vector>

namespace foresight {
namespace {

void WriteBytes(const std::filesystem::path& path, const std::vector<std::uint8_t>& bytes) {
  std::ofstream out(path, std::ios::binary);
  out.write(reinterpret_cast<const char*>(bytes.data()), static_cast<std::streamsize>(bytes.size()));
}

// How a seed frame is encoded: which pipeline takes it (and so the upscale factor from the
// source size), depth as raw Z16 or one byte a pixel, RGB or not.
struct Encoding {
  std::size_t pipeline = 0;  // index into kPipelineSizes
  bool raw_depth = true;
  bool with_rgb = true;
};
constexpr int kSourceWidthPx = 64, kSourceHeightPx = 48;

// A scene at its file's poses, rendered by the reference camera scaled to width x height.
sim_hil::RgbdFrame Render(const std::filesystem::path& scene_file, int width_px, int height_px) {
  const sim_hil::Scenario scene = sim_hil::LoadScenario(scene_file);
  std::vector<sim_hil::ObjectPose> poses;
  for (const sim_hil::SceneObject& o : scene.objects) {
    sim_hil::ObjectPose p;
    p.p_W = o.p_W;
    p.q_WB = Eigen::AngleAxisd(o.rpy_rad.z(), Eigen::Vector3d::UnitZ()) *
             Eigen::AngleAxisd(o.rpy_rad.y(), Eigen::Vector3d::UnitY()) *
             Eigen::AngleAxisd(o.rpy_rad.x(), Eigen::Vector3d::UnitX());
    p.yaw_rad = o.rpy_rad.z();
    poses.push_back(p);
  }
  sim_hil::CameraConfig camera;
  camera.model = fuzz::perception_frame::ScaledReferenceCamera(width_px, height_px);
  sim_hil::SceneRenderer renderer(camera);
  return renderer.RenderRgbd(sim_hil::RenderBodies(scene, poses));
}

// The frame in fuzz_perception_frame's layout.
std::vector<std::uint8_t> Encode(const sim_hil::RgbdFrame& frame, const Encoding& e) {
  using fuzz::perception_frame::kPipelineShift, fuzz::perception_frame::kPipelineSizes,
      fuzz::perception_frame::kRawDepth, fuzz::perception_frame::kWithRgb;
  const int width_px = frame.depth.cols, height_px = frame.depth.rows;
  const auto flags = static_cast<std::uint8_t>((e.pipeline << kPipelineShift) | (e.raw_depth ? kRawDepth : 0) |
                                               (e.with_rgb ? kWithRgb : 0));
  const int upscale = kPipelineSizes[e.pipeline].width_px / width_px;
  std::vector<std::uint8_t> bytes = {static_cast<std::uint8_t>(width_px - 1), static_cast<std::uint8_t>(height_px - 1),
                                     flags, static_cast<std::uint8_t>(upscale - 1)};
  for (int y = 0; y < height_px; ++y) {
    for (int x = 0; x < width_px; ++x) {
      const std::uint16_t d_mm = frame.depth.at<std::uint16_t>(y, x);
      if (e.raw_depth) {
        bytes.insert(bytes.end(), {static_cast<std::uint8_t>(d_mm & 0xFF), static_cast<std::uint8_t>(d_mm >> 8)});
      } else {
        bytes.push_back(static_cast<std::uint8_t>(std::clamp((d_mm - 600) / 2, 0, 255)));  // 600 mm + 2 mm a step
      }
    }
  }
  for (int y = 0; e.with_rgb && y < height_px; ++y) {
    for (int x = 0; x < width_px; ++x) {
      const cv::Vec3b c = frame.rgb.at<cv::Vec3b>(y, x);
      bytes.insert(bytes.end(), {c[0], c[1], c[2]});
    }
  }
  return bytes;
}

void WritePerceptionSeeds(const std::filesystem::path& source_dir, const std::filesystem::path& dir) {
  using fuzz::perception_frame::kPipelineSizes;
  struct Seed {
    const char* scene;
    const char* name;
    Encoding encoding;
  };
  constexpr Seed kSeeds[] = {
      {"vft/simple/testo01.txt", "testo01_640x480_z16_rgb", {0, true, true}},
      {"vft/hard/test10.txt", "test10_640x480_z8_rgb", {0, false, true}},
      {"vft/hard/test10.txt", "test10_320x240_z16", {1, true, false}},
  };
  std::filesystem::create_directories(dir);
  for (const Seed& seed : kSeeds) {
    const sim_hil::RgbdFrame frame =
        Render(source_dir / "sim_hil/scenarios" / seed.scene, kSourceWidthPx, kSourceHeightPx);
    WriteBytes(dir / (std::string(seed.name) + ".frame"), Encode(frame, seed.encoding));
  }
}

}  // namespace
}  // namespace foresight

int main(int argc, char** argv) {
  if (argc != 3) {
    std::fprintf(stderr, "usage: fuzz_make_frame_seeds SOURCE_DIR OUT_DIR\n");
    return 2;
  }
  try {
    foresight::WritePerceptionSeeds(argv[1], argv[2]);
  } catch (const std::exception& e) {
    std::fprintf(stderr, "fuzz_make_frame_seeds: %s\n", e.what());
    return 1;
  }
  return 0;
}
