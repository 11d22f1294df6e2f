// A simulated RGB-D camera and the oracle heightmap, rendered on the CPU by a z-buffer
// rasteriser over the objects' prism (or mesh) triangles. Depth is Z16-style: uint16 in units of
// depth_unit_m along the camera's optical axis, 0 = no measurement (like a RealSense D435).
// Camera frame C: x right, y down, z forward (optical axis).
#pragma once

#include "foresight/models/camera_model.hpp"
#include "foresight/models/shapes.hpp"
#include "foresight/models/workspace.hpp"
#include "foresight/sim_hil/block_meshes.hpp"

#include <Eigen/Geometry>
#include <opencv2/core.hpp>

#include <array>
#include <cstdint>
#include <span>
#include <vector>

namespace foresight::sim_hil {

// Depth error of a stereo camera: Gaussian with sigma = base + quadratic * z^2, holes at depth
// edges (with a probability) and at random pixels. Drawn from `seed` (deterministic).
struct DepthNoise {
  bool enabled = false;
  double sigma_base_m = 0.0005;
  double sigma_quadratic_per_m = 0.002;
  double edge_jump_m = 0.01;  // neighbours differing by more than this make an edge
  double edge_dropout_probability = 0.5;
  double random_dropout_probability = 0.01;
  std::uint64_t seed = 0;
};

// Colour error of a real sensor under a lamp: brightness falling off towards the image corners
// (quadratically in the distance from the principal point) and Gaussian noise per pixel and
// channel. Drawn from `seed` (deterministic).
struct ColourNoise {
  bool enabled = false;
  double corner_falloff = 0.2;  // the corners get (1 - this) of the centre's brightness
  double sigma_counts = 4.0;    // per channel, in 8-bit counts
  std::uint64_t seed = 0;
};

struct CameraConfig {
  // Intrinsics, depth unit and pose of the simulated camera. The pose: 0.8 m above the workspace
  // centre looking straight down, image x along world +x and image y along world -y.
  models::CameraModel model{.X_WC = DefaultCameraPose()};
  DepthNoise noise{};
  ColourNoise colour_noise{};

  static Eigen::Isometry3d DefaultCameraPose();
};

struct RgbdFrame {
  cv::Mat rgb;    // CV_8UC3, channels in R, G, B order
  cv::Mat depth;  // CV_16UC1, units of camera.model.depth_unit_m, 0 = invalid
  CameraConfig camera{};
};

// One body to draw: its cross-section prism (as in ShapeDef), pose and colour in [0, 1]. With a
// mesh, the mesh's triangles are drawn instead of the prism (the mesh is not owned: it must
// outlive every render of the body).
struct RenderBody {
  models::Footprint cross_section_B;
  double height_m = 0.045;
  Eigen::Isometry3d X_WB = Eigen::Isometry3d::Identity();
  Eigen::Vector3d rgb = Eigen::Vector3d::Constant(0.5);
  const TriangleMesh* mesh = nullptr;
};

// The box of a finger pad or other tool, as a RenderBody.
RenderBody BoxBody(const Eigen::Vector3d& half_extents_m, const Eigen::Isometry3d& X_WB, const Eigen::Vector3d& rgb);

// A triangle with its shaded colour (the renderer's scratch): vertices in the world, or on the
// screen as (x px, y px, z-buffer key).
struct RenderTriangle {
  std::array<Eigen::Vector3d, 3> p;
  cv::Vec3b colour;
};

// Renders frames; holds its buffers, so reuse one renderer per camera. Not thread-safe: one
// thread per renderer. Output is a pure function of (camera, noise seed, bodies).
class SceneRenderer {
 public:
  explicit SceneRenderer(const CameraConfig& camera = {}, const models::HeightmapGrid& grid = {});

  const CameraConfig& camera() const { return camera_; }
  const models::HeightmapGrid& grid() const { return grid_; }
  // The depth and colour noise of the next frames is drawn from `seed` (a streaming camera draws
  // per frame).
  void SetNoiseSeed(std::uint64_t seed) { camera_.noise.seed = camera_.colour_noise.seed = seed; }

  // Colour and depth as the camera sees the table (grey, z = 0) and the bodies.
  RgbdFrame RenderRgbd(std::span<const RenderBody> bodies);
  // The same frame into `frame`, reusing its images' buffers when they have the frame's size and
  // type (no allocation then, after the first call on this renderer): anyone still holding the
  // previous images sees them overwritten.
  void RenderRgbd(std::span<const RenderBody> bodies, RgbdFrame* frame);
  // The same frame in parts, for several threads: BeginRgbd (alone on this renderer) projects the
  // scene and sizes `frame`; then RasterBand for every band and, once all of those are done,
  // NoiseBand for every band, each band once, in any order, on any threads (distinct bands touch
  // distinct rows). `bodies` need not outlive BeginRgbd. Throws nothing after BeginRgbd.
  static constexpr int kBandRows = 16;
  int bands() const;  // row bands of kBandRows rows (the last one may be shorter)
  void BeginRgbd(std::span<const RenderBody> bodies, RgbdFrame* frame);
  void RasterBand(int band, RgbdFrame* frame);
  void NoiseBand(int band, RgbdFrame* frame);
  // Oracle top-down maps over the grid: height above the table (CV_32FC1, m) and colour
  // (CV_8UC3, RGB) of the highest surface in each cell.
  void RenderHeightmap(std::span<const RenderBody> bodies, cv::Mat* height_m, cv::Mat* rgb);

 private:
  CameraConfig camera_;
  models::HeightmapGrid grid_;
  cv::Mat key_;                         // CV_64FC1 z-buffer key (smaller is nearer)
  cv::Mat clean_;                       // CV_16UC1 depth before noise
  cv::Mat scratch_;                     // CV_64FC1, two image rows' worth per band
  std::vector<RenderTriangle> tris_;    // the scene in the world, rebuilt per frame
  std::vector<RenderTriangle> screen_;  // its triangles in front of the camera, on the screen
};

// Images for people: false-colour depth (invalid pixels black) and heightmap (0 .. max_m).
cv::Mat FalseColourDepth(const cv::Mat& depth_u16);
cv::Mat FalseColourHeight(const cv::Mat& height_m, double max_m = 0.1);
// Writes an RGB (or single-channel) image as PNG; throws std::runtime_error naming the path.
void WritePng(const std::string& path, const cv::Mat& image_rgb);

}  // namespace foresight::sim_hil
