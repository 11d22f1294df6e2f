#include "foresight/sim_hil/rgbd_camera.hpp"

#include "foresight/models/random.hpp"

#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>

namespace foresight::sim_hil {
namespace {

using models::Vec2;

constexpr double kFar = std::numeric_limits<double>::max();
const Eigen::Vector3d kTableRgb(0.55, 0.55, 0.52);
const Eigen::Vector3d kLightDir_W = Eigen::Vector3d(0.3, -0.2, 1.0).normalized();

struct Triangle {
  std::array<Eigen::Vector3d, 3> p_W;
  cv::Vec3b colour;
};

cv::Vec3b Shade(const Eigen::Vector3d& rgb, const Eigen::Vector3d& normal_W) {
  const double light = 0.65 + 0.35 * std::abs(normal_W.dot(kLightDir_W));
  cv::Vec3b c;
  for (int i = 0; i < 3; ++i) c[i] = static_cast<std::uint8_t>(std::clamp(rgb[i] * light, 0.0, 1.0) * 255.0 + 0.5);
  return c;
}

// Triangles of each prism part: top and bottom fans and the side quads.
void Triangulate(const RenderBody& body, std::vector<Triangle>* out) {
  const double h = 0.5 * body.height_m;
  for (const models::ConvexPolygon& part : body.cross_section_B.parts()) {
    const int n = part.size();
    auto at = [&](int i, double z) { return Eigen::Vector3d(body.X_WB * Eigen::Vector3d(part[i].x(), part[i].y(), z)); };
    const Eigen::Vector3d up = body.X_WB.linear() * Eigen::Vector3d::UnitZ();
    for (int i = 1; i + 1 < n; ++i) {
      out->push_back({{at(0, h), at(i, h), at(i + 1, h)}, Shade(body.rgb, up)});
      out->push_back({{at(0, -h), at(i + 1, -h), at(i, -h)}, Shade(body.rgb, -up)});
    }
    for (int i = 0; i < n; ++i) {
      const int j = (i + 1) % n;
      const Vec2 e = part[j] - part[i];
      const Eigen::Vector3d normal = body.X_WB.linear() * Eigen::Vector3d(e.y(), -e.x(), 0).normalized();
      const cv::Vec3b c = Shade(body.rgb, normal);
      out->push_back({{at(i, -h), at(j, -h), at(j, h)}, c});
      out->push_back({{at(i, -h), at(j, h), at(i, h)}, c});
    }
  }
}

// Fills pixels whose centre lies in the screen triangle (x, y), keeping the smallest key,
// which is interpolated linearly in screen space.
void Raster(const std::array<Eigen::Vector3d, 3>& s, const cv::Vec3b& colour, cv::Mat* key, cv::Mat* rgb) {
  const double area = (s[1].x() - s[0].x()) * (s[2].y() - s[0].y()) - (s[2].x() - s[0].x()) * (s[1].y() - s[0].y());
  if (std::abs(area) < 1e-12) return;
  const int x0 = std::max(0, static_cast<int>(std::ceil(std::min({s[0].x(), s[1].x(), s[2].x()}))));
  const int x1 = std::min(key->cols - 1, static_cast<int>(std::floor(std::max({s[0].x(), s[1].x(), s[2].x()}))));
  const int y0 = std::max(0, static_cast<int>(std::ceil(std::min({s[0].y(), s[1].y(), s[2].y()}))));
  const int y1 = std::min(key->rows - 1, static_cast<int>(std::floor(std::max({s[0].y(), s[1].y(), s[2].y()}))));
  for (int y = y0; y <= y1; ++y) {
    double* key_row = key->ptr<double>(y);
    cv::Vec3b* rgb_row = rgb->ptr<cv::Vec3b>(y);
    for (int x = x0; x <= x1; ++x) {
      const double w0 = ((s[1].x() - x) * (s[2].y() - y) - (s[2].x() - x) * (s[1].y() - y)) / area;
      const double w1 = ((s[2].x() - x) * (s[0].y() - y) - (s[0].x() - x) * (s[2].y() - y)) / area;
      const double w2 = 1.0 - w0 - w1;
      constexpr double kEdge = -1e-9;
      if (w0 < kEdge || w1 < kEdge || w2 < kEdge) continue;
      const double k = w0 * s[0].z() + w1 * s[1].z() + w2 * s[2].z();
      if (k < key_row[x]) {
        key_row[x] = k;
        rgb_row[x] = colour;
      }
    }
  }
}

}  // namespace

Eigen::Isometry3d CameraConfig::DefaultCameraPose() {
  Eigen::Isometry3d X = Eigen::Isometry3d::Identity();
  X.linear() = Eigen::Vector3d(1.0, -1.0, -1.0).asDiagonal();
  X.translation() = Eigen::Vector3d(0.5, 0.0, 0.8);
  return X;
}

RenderBody BoxBody(const Eigen::Vector3d& half_extents_m, const Eigen::Isometry3d& X_WB, const Eigen::Vector3d& rgb) {
  RenderBody b;
  b.cross_section_B = models::Footprint(models::ConvexPolygon::Box(Vec2::Zero(), half_extents_m.x(), half_extents_m.y()));
  b.height_m = 2.0 * half_extents_m.z();
  b.X_WB = X_WB;
  b.rgb = rgb;
  return b;
}

SceneRenderer::SceneRenderer(const CameraConfig& camera, const models::HeightmapGrid& grid)
    : camera_(camera), grid_(grid) {}

RgbdFrame SceneRenderer::RenderRgbd(std::span<const RenderBody> bodies) {
  const models::CameraModel& k = camera_.model;
  key_.create(k.height_px, k.width_px, CV_64FC1);
  key_.setTo(kFar);
  RgbdFrame frame;
  frame.camera = camera_;
  frame.rgb.create(k.height_px, k.width_px, CV_8UC3);
  frame.rgb.setTo(cv::Scalar(0, 0, 0));

  // Scene triangles: a table larger than the view, then every body.
  std::vector<Triangle> tris;
  const cv::Vec3b table = Shade(kTableRgb, Eigen::Vector3d::UnitZ());
  const Eigen::Vector3d c00(-1.5, -2.0, 0.0), c10(2.5, -2.0, 0.0), c11(2.5, 2.0, 0.0), c01(-1.5, 2.0, 0.0);
  tris.push_back({{c00, c10, c11}, table});
  tris.push_back({{c00, c11, c01}, table});
  for (const RenderBody& body : bodies) Triangulate(body, &tris);

  // Perspective projection; the key is -1/z, which is linear in screen space.
  const Eigen::Isometry3d X_CW = k.X_WC.inverse();
  for (const Triangle& t : tris) {
    std::array<Eigen::Vector3d, 3> s;
    bool visible = true;
    for (int i = 0; i < 3; ++i) {
      const Eigen::Vector3d p_C = X_CW * t.p_W[static_cast<std::size_t>(i)];
      if (p_C.z() < 0.05) visible = false;
      s[static_cast<std::size_t>(i)] = {k.fx_px * p_C.x() / p_C.z() + k.cx_px, k.fy_px * p_C.y() / p_C.z() + k.cy_px,
                                        -1.0 / p_C.z()};
    }
    if (visible) Raster(s, t.colour, &key_, &frame.rgb);
  }

  // Depth in Z16 units, then the optional noise model.
  frame.depth.create(k.height_px, k.width_px, CV_16UC1);
  for (int y = 0; y < k.height_px; ++y) {
    const double* key_row = key_.ptr<double>(y);
    std::uint16_t* d = frame.depth.ptr<std::uint16_t>(y);
    for (int x = 0; x < k.width_px; ++x) {
      const double z = key_row[x] < 0.0 ? -1.0 / key_row[x] : 0.0;
      d[x] = static_cast<std::uint16_t>(std::clamp(std::round(z / k.depth_unit_m), 0.0, 65535.0));
    }
  }
  const DepthNoise& noise = camera_.noise;
  if (noise.enabled) {
    const cv::Mat clean = frame.depth.clone();
    models::RandomStream rng(models::HashKeys(noise.seed, 0xde97));
    const auto jump = static_cast<int>(std::round(noise.edge_jump_m / k.depth_unit_m));
    for (int y = 0; y < k.height_px; ++y) {
      std::uint16_t* d = frame.depth.ptr<std::uint16_t>(y);
      for (int x = 0; x < k.width_px; ++x) {
        const int v = clean.at<std::uint16_t>(y, x);
        bool edge = false;
        for (const auto& [dx, dy] : {std::pair{1, 0}, std::pair{-1, 0}, std::pair{0, 1}, std::pair{0, -1}}) {
          const int xx = x + dx, yy = y + dy;
          if (xx >= 0 && yy >= 0 && xx < k.width_px && yy < k.height_px &&
              std::abs(clean.at<std::uint16_t>(yy, xx) - v) > jump) {
            edge = true;
          }
        }
        const double u_edge = rng.Uniform(), u_hole = rng.Uniform(), n = rng.Normal();
        if ((edge && u_edge < noise.edge_dropout_probability) || u_hole < noise.random_dropout_probability || v == 0) {
          d[x] = 0;
          continue;
        }
        const double z = v * k.depth_unit_m;
        const double sigma = noise.sigma_base_m + noise.sigma_quadratic_per_m * z * z;
        d[x] = static_cast<std::uint16_t>(std::clamp(std::round((z + sigma * n) / k.depth_unit_m), 1.0, 65535.0));
      }
    }
  }
  return frame;
}

void SceneRenderer::RenderHeightmap(std::span<const RenderBody> bodies, cv::Mat* height_m, cv::Mat* rgb) {
  // Orthographic view from above: screen x = column (world y), screen y = row (world x); the key
  // is minus the height, so the highest surface wins.
  key_.create(grid_.rows, grid_.cols, CV_64FC1);
  key_.setTo(0.0);
  rgb->create(grid_.rows, grid_.cols, CV_8UC3);
  rgb->setTo(Shade(kTableRgb, Eigen::Vector3d::UnitZ()));
  std::vector<Triangle> tris;
  for (const RenderBody& body : bodies) Triangulate(body, &tris);
  const models::Workspace& ws = grid_.workspace;
  for (const Triangle& t : tris) {
    std::array<Eigen::Vector3d, 3> s;
    for (int i = 0; i < 3; ++i) {
      const Eigen::Vector3d& p = t.p_W[static_cast<std::size_t>(i)];
      s[static_cast<std::size_t>(i)] = {(p.y() - ws.y_min_m) / grid_.resolution_m,
                                        (p.x() - ws.x_min_m) / grid_.resolution_m, -p.z()};
    }
    Raster(s, t.colour, &key_, rgb);
  }
  height_m->create(grid_.rows, grid_.cols, CV_32FC1);
  for (int r = 0; r < grid_.rows; ++r) {
    for (int c = 0; c < grid_.cols; ++c) height_m->at<float>(r, c) = static_cast<float>(std::max(0.0, -key_.at<double>(r, c)));
  }
}

cv::Mat FalseColourDepth(const cv::Mat& depth_u16) {
  double lo = 0.0, hi = 0.0;
  cv::Mat valid = depth_u16 > 0;
  cv::minMaxLoc(depth_u16, &lo, &hi, nullptr, nullptr, valid);
  cv::Mat scaled;
  depth_u16.convertTo(scaled, CV_8UC1, hi > lo ? -255.0 / (hi - lo) : 0.0, hi > lo ? 255.0 * hi / (hi - lo) : 0.0);
  cv::Mat bgr;
  cv::applyColorMap(scaled, bgr, cv::COLORMAP_TURBO);
  bgr.setTo(cv::Scalar(0, 0, 0), ~valid);
  cv::Mat rgb;
  cv::cvtColor(bgr, rgb, cv::COLOR_BGR2RGB);
  return rgb;
}

cv::Mat FalseColourHeight(const cv::Mat& height_m, double max_m) {
  cv::Mat scaled;
  height_m.convertTo(scaled, CV_8UC1, 255.0 / max_m);
  cv::Mat bgr, rgb;
  cv::applyColorMap(scaled, bgr, cv::COLORMAP_VIRIDIS);
  cv::cvtColor(bgr, rgb, cv::COLOR_BGR2RGB);
  return rgb;
}

void WritePng(const std::string& path, const cv::Mat& image_rgb) {
  cv::Mat out;
  if (image_rgb.channels() == 3) {
    cv::cvtColor(image_rgb, out, cv::COLOR_RGB2BGR);  // into a new buffer: the caller's image is left alone
  } else {
    out = image_rgb;
  }
  bool ok = false;
  try {
    ok = cv::imwrite(path, out);
  } catch (const cv::Exception& e) {
    throw std::runtime_error(path + ": cannot write PNG: " + e.what());
  }
  if (!ok) throw std::runtime_error(path + ": cannot write PNG");
}

}  // namespace foresight::sim_hil
