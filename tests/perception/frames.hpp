// Test helpers for perception: blocks and frames rendered by the reference world's camera.
#pragma once

#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <cstdint>
#include <span>

#include "foresight/models/shapes.hpp"
#include "foresight/perception/rgbd_input.hpp"
#include "foresight/sim_hil/rgbd_camera.hpp"
#include "foresight/sim_hil/scenario.hpp"

namespace foresight::perception::test {

inline const Eigen::Vector3d kBlue = sim_hil::kTargetRgb;
inline const Eigen::Vector3d kOrange{242 / 255.0, 142 / 255.0, 43 / 255.0};
inline const Eigen::Vector3d kGreen{89 / 255.0, 161 / 255.0, 79 / 255.0};
inline const Eigen::Vector3d kYellow{237 / 255.0, 201 / 255.0, 72 / 255.0};

// An upright prism with the given cross-section standing on the table at (x, y, yaw).
inline sim_hil::RenderBody Prism(const models::Footprint& cross_section_B, double height_m, double x, double y,
                                 double yaw, const Eigen::Vector3d& rgb) {
  sim_hil::RenderBody b;
  b.cross_section_B = cross_section_B;
  b.height_m = height_m;
  b.X_WB.translation() = Eigen::Vector3d(x, y, 0.5 * height_m);
  b.X_WB.linear() = Eigen::AngleAxisd(yaw, Eigen::Vector3d::UnitZ()).toRotationMatrix();
  b.rgb = rgb;
  return b;
}

// One of the published blocks, upright.
inline sim_hil::RenderBody Block(models::ShapeClass shape, double x, double y, double yaw, const Eigen::Vector3d& rgb) {
  const models::ShapeDef& def = models::GetShape(shape);
  return Prism(def.cross_section_B, def.height_m, x, y, yaw, rgb);
}

// A 640 x 480 frame from the default camera (0.8 m above the workspace centre).
inline sim_hil::RgbdFrame Render(std::span<const sim_hil::RenderBody> bodies, bool noise = false,
                                 std::uint64_t seed = 0) {
  sim_hil::CameraConfig camera;
  camera.noise.enabled = noise;
  camera.noise.seed = seed;
  sim_hil::SceneRenderer renderer(camera);
  return renderer.RenderRgbd(bodies);
}

// The frame as perception input (shares the images).
inline RgbdInput Input(const sim_hil::RgbdFrame& frame) { return {frame.depth, frame.rgb, frame.camera.model}; }

// IoU of two world footprints sampled on a 0.5 mm lattice over their joint bounding box.
inline double FootprintIou(const models::Footprint& a, const models::Footprint& b) {
  models::Vec2 lo = models::Vec2::Constant(1e9), hi = models::Vec2::Constant(-1e9);
  for (const models::Footprint* f : {&a, &b}) {
    for (const models::ConvexPolygon& p : f->parts()) {
      for (const models::Vec2& v : p.vertices()) lo = lo.cwiseMin(v), hi = hi.cwiseMax(v);
    }
  }
  constexpr double kStep_m = 0.0005;
  const int nx = static_cast<int>(std::ceil((hi.x() - lo.x()) / kStep_m));
  const int ny = static_cast<int>(std::ceil((hi.y() - lo.y()) / kStep_m));
  int in_a = 0, in_b = 0, both = 0;
  for (int i = 0; i < nx; ++i) {
    for (int j = 0; j < ny; ++j) {
      const models::Vec2 p(lo.x() + kStep_m * i, lo.y() + kStep_m * j);
      const bool ia = a.Contains(p), ib = b.Contains(p);
      in_a += ia, in_b += ib, both += ia && ib;
    }
  }
  return static_cast<double>(both) / std::max(1, in_a + in_b - both);
}

}  // namespace foresight::perception::test
