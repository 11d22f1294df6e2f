#include "foresight/sim_hil/rgbd_camera.hpp"

#include "foresight/models/random.hpp"

#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include <algorithm>
#include <bit>
#include <cmath>
#include <limits>
#include <numbers>
#include <stdexcept>

namespace foresight::sim_hil {
namespace {

using models::Vec2;

constexpr double kFar = std::numeric_limits<double>::max();
constexpr double kEdge = -1e-9;  // a pixel centre on a triangle's edge is inside
const Eigen::Vector3d kTableRgb(0.55, 0.55, 0.52);
const Eigen::Vector3d kLightDir_W = Eigen::Vector3d(0.3, -0.2, 1.0).normalized();

cv::Vec3b Shade(const Eigen::Vector3d& rgb, const Eigen::Vector3d& normal_W) {
  const double light = 0.65 + 0.35 * std::abs(normal_W.dot(kLightDir_W));
  cv::Vec3b c;
  for (int i = 0; i < 3; ++i)
    c[i] = static_cast<std::uint8_t>(std::lround(std::clamp(rgb[i] * light, 0.0, 1.0) * 255.0));
  return c;
}

// The body's mesh triangles in the world, each shaded by its own normal.
void TriangulateMesh(const RenderBody& body, std::vector<RenderTriangle>* out) {
  for (const std::array<Eigen::Vector3d, 3>& t : body.mesh->triangles_B) {
    const Eigen::Vector3d a = body.X_WB * t[0], b = body.X_WB * t[1], c = body.X_WB * t[2];
    const Eigen::Vector3d normal = (b - a).cross(c - a);
    const double length = normal.norm();
    if (length <= 0.0) continue;  // a degenerate triangle covers no pixel
    out->push_back({{a, b, c}, Shade(body.rgb, normal / length)});
  }
}

// Triangles of each prism part: top and bottom fans and the side quads (or the mesh's).
void Triangulate(const RenderBody& body, std::vector<RenderTriangle>* out) {
  if (body.mesh != nullptr) {
    TriangulateMesh(body, out);
    return;
  }
  const double h = 0.5 * body.height_m;
  for (const models::ConvexPolygon& part : body.cross_section_B.parts()) {
    const int n = part.size();
    auto at = [&](int i, double z) {
      return Eigen::Vector3d(body.X_WB * Eigen::Vector3d(part[i].x(), part[i].y(), z));
    };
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

// Bounds the columns of row y that the exact test in Raster can accept: outside them every edge
// function, as Raster evaluates it, is below kEdge. Each edge function is linear along the row,
// w(x) = a + b x; its crossing of kEdge, widened by two columns, bounds the row where |b| is far
// above the rounding error of both Raster's and this evaluation (so the widening covers it);
// flatter edges do not bound it. Keeps [*lo, *hi] within the triangle's clamped bounding box.
void RowSpan(const std::array<Eigen::Vector3d, 3>& s, double area, double y, double error, int* lo, int* hi) {
  const double a0 = (s[1].x() * (s[2].y() - y) - s[2].x() * (s[1].y() - y)) / area;
  const double a1 = (s[2].x() * (s[0].y() - y) - s[0].x() * (s[2].y() - y)) / area;
  const std::array<double, 3> a = {a0, a1, 1.0 - a0 - a1};
  const std::array<double, 3> b = {(s[1].y() - s[2].y()) / area, (s[2].y() - s[0].y()) / area,
                                   (s[0].y() - s[1].y()) / area};
  const double x_lo = *lo, x_hi = *hi;
  double first = x_lo, last = x_hi;
  for (int i = 0; i < 3; ++i) {
    if (std::abs(b[i]) < 8.0 * error) continue;
    const double crossing = (kEdge - a[i]) / b[i];
    if (b[i] > 0.0) {
      first = std::max(first, std::ceil(std::clamp(crossing - 2.0, x_lo - 1.0, x_hi + 1.0)));
    } else {
      last = std::min(last, std::floor(std::clamp(crossing + 2.0, x_lo - 1.0, x_hi + 1.0)));
    }
  }
  *lo = static_cast<int>(first);
  *hi = static_cast<int>(last);
}

// Fills pixels of rows [row_begin, row_end) whose centre lies in the screen triangle (x, y),
// keeping the smallest key, which is interpolated linearly in screen space. `scratch`: 2 x
// key->cols doubles.
void Raster(const std::array<Eigen::Vector3d, 3>& s, const cv::Vec3b& colour, int row_begin, int row_end,
            double* scratch, cv::Mat* key, cv::Mat* rgb) {
  const double area = (s[1].x() - s[0].x()) * (s[2].y() - s[0].y()) - (s[2].x() - s[0].x()) * (s[1].y() - s[0].y());
  if (std::abs(area) < 1e-12) return;
  const double min_x = std::min({s[0].x(), s[1].x(), s[2].x()}), max_x = std::max({s[0].x(), s[1].x(), s[2].x()});
  const double min_y = std::min({s[0].y(), s[1].y(), s[2].y()}), max_y = std::max({s[0].y(), s[1].y(), s[2].y()});
  const int x0 = std::max(0, static_cast<int>(std::ceil(min_x)));
  const int x1 = std::min(key->cols - 1, static_cast<int>(std::floor(max_x)));
  const int y0 = std::max(row_begin, static_cast<int>(std::ceil(min_y)));
  const int y1 = std::min(row_end - 1, static_cast<int>(std::floor(max_y)));
  // A generous bound on the rounding error of the edge functions over the bounding box, in
  // units of w: products of coordinate spans over the area, times 2^-44.
  const double span_x = max_x - min_x, span_y = max_y - min_y;
  const double reach = std::max({std::abs(min_x), std::abs(max_x), span_x});
  const double error = 0x1.0p-44 * ((span_x + reach) * span_y / std::abs(area) + 1.0);
  const double s0x = s[0].x(), s0y = s[0].y(), s1x = s[1].x(), s1y = s[1].y(), s2x = s[2].x(), s2y = s[2].y();
  double* w0s = scratch;
  double* w1s = scratch + key->cols;
  for (int y = y0; y <= y1; ++y) {
    int first = x0, last = x1;
    RowSpan(s, area, y, error, &first, &last);
    // The barycentric weights first, in a loop that vectorises, then the tests and writes.
    for (int x = first; x <= last; ++x) {
      w0s[x] = ((s1x - x) * (s2y - y) - (s2x - x) * (s1y - y)) / area;
      w1s[x] = ((s2x - x) * (s0y - y) - (s0x - x) * (s2y - y)) / area;
    }
    double* key_row = key->ptr<double>(y);
    cv::Vec3b* rgb_row = rgb->ptr<cv::Vec3b>(y);
    for (int x = first; x <= last; ++x) {
      const double w0 = w0s[x], w1 = w1s[x];
      const double w2 = 1.0 - w0 - w1;
      if (w0 < kEdge || w1 < kEdge || w2 < kEdge) continue;
      const double k = w0 * s[0].z() + w1 * s[1].z() + w2 * s[2].z();
      if (k < key_row[x]) {
        key_row[x] = k;
        rgb_row[x] = colour;
      }
    }
  }
}

// Z16 counts of x: exactly static_cast<uint16_t>(std::clamp(std::round(x), lo, 65535.0)) for
// finite x and lo in {0, 1}, without the libm call (round half away from zero on the fraction,
// which x - trunc(x) gives exactly below 2^52).
std::uint16_t ToCounts(double x, double lo) {
  if (!(x < 65535.0)) return 65535;
  if (x < 0.5) return static_cast<std::uint16_t>(lo);
  const auto whole = static_cast<std::int64_t>(x);
  return static_cast<std::uint16_t>(x - static_cast<double>(whole) >= 0.5 ? whole + 1 : whole);
}

// Horner's rule for sum c[i] x^i.
template <std::size_t N>
constexpr double Polynomial(const std::array<double, N>& c, double x) {
  double p = c[N - 1];
  for (std::size_t i = N - 1; i-- > 0;) p = p * x + c[i];
  return p;
}

// Series coefficients: atanh(s) / s in s^2 (1/(2i+1)), cos t and sin t / t in t^2.
constexpr std::array<double, 10> kAtanhSeries = [] {
  std::array<double, 10> c{};
  for (std::size_t i = 0; i < c.size(); ++i) c[i] = 1.0 / static_cast<double>(2 * i + 1);
  return c;
}();
constexpr std::array<double, 9> TaylorSeries(int first_power) {
  std::array<double, 9> c{};
  double factorial = 1.0;
  for (int n = 2; n <= first_power; ++n) factorial *= n;
  for (std::size_t i = 0; i < c.size(); ++i) {
    c[i] = (i % 2 == 0 ? 1.0 : -1.0) / factorial;
    const int n = first_power + 2 * static_cast<int>(i);
    factorial *= (n + 1) * (n + 2);
  }
  return c;
}
constexpr std::array<double, 9> kCosSeries = TaylorSeries(0), kSinSeries = TaylorSeries(1);

// The two factors of RandomStream::Normal's Box-Muller value sqrt(-2 log u1) cos(2 pi u2), from
// its two uniforms, without libm: -2 log u1 into *neg_2_log and the cosine into *cosine. Within
// 1e-14 of libm's (measured below 5e-15 over 2e8 draws and the edges of every range); written
// branch-free in integer and double arithmetic so that a loop over it vectorises.
// log: u1 = m 2^e with m in [sqrt(1/2), sqrt(2)], log m = 2 atanh(s), s = (m - 1) / (m + 1),
// |s| <= 0.1716, by the series to s^19 (the rest below 1e-17 relative).
// cos: u2 less the nearest quarter turn (exact), then the cosine or sine series of the angle,
// |t| <= pi/4, to t^16 / t^17 (the rest below 1e-17).
void SeriesNormalFactors(double u1, double u2, double* neg_2_log, double* cosine) {
  constexpr std::uint64_t kMantissa = 0x000fffffffffffffULL, kOne = 0x3ff0000000000000ULL;
  constexpr std::uint64_t kSqrt2Mantissa = std::bit_cast<std::uint64_t>(std::numbers::sqrt2) & kMantissa;
  const auto bits = std::bit_cast<std::uint64_t>(u1);
  // 1 where the mantissa exceeds sqrt(2)'s: a carry into bit 52 (a compare would not vectorise).
  const std::uint64_t big = ((bits & kMantissa) + (kMantissa - kSqrt2Mantissa)) >> 52;
  const double m = std::bit_cast<double>(((bits & kMantissa) | kOne) - (big << 52));
  const double e = std::bit_cast<double>((bits >> 52) + big + 0x4330000000000000ULL) - (0x1p52 + 1023.0);
  const double s = (m - 1.0) / (m + 1.0);
  *neg_2_log = -2.0 * (e * std::numbers::ln2 + 2.0 * s * Polynomial(kAtanhSeries, s * s));

  const double turns = 4.0 * u2 + 0x1.8p52;  // the nearest quarter turn q, in the low bits
  const std::uint64_t q = std::bit_cast<std::uint64_t>(turns);
  const double t = 2.0 * std::numbers::pi * (u2 - 0.25 * (turns - 0x1.8p52)), t2 = t * t;
  const double cos_t = Polynomial(kCosSeries, t2), sin_t = t * Polynomial(kSinSeries, t2);
  // cos(t + q pi/2): cos t, -sin t, -cos t, sin t, by bit masks.
  const std::uint64_t odd = 0 - (q & 1), sign = (((q + 1) >> 1) & 1) << 63;
  *cosine = std::bit_cast<double>(
      ((std::bit_cast<std::uint64_t>(cos_t) & ~odd) | (std::bit_cast<std::uint64_t>(sin_t) & odd)) ^ sign);
}

// The bound on |series normal - libm normal| that the rounding test assumes: far above the
// series' error, so only a wrong series could make the test pass wrongly.
constexpr double kNormalError = 1e-9;

// RandomStream::Normal of pixel `pixel` of the stream `key` (its draws 4p+3 and 4p+4).
double ExactNormal(std::uint64_t key, std::int64_t pixel) {
  models::RandomStream rng(key);
  for (std::int64_t i = 0; i < 4 * pixel + 2; ++i) rng.NextU64();  // a counter step
  return rng.Normal();
}

// The noise model over rows [row_begin, row_end) of a clean Z16 image: a hole at an edge pixel
// with edge_dropout_probability, anywhere with random_dropout_probability, else Gaussian depth
// error. Pixel p (row-major) takes draws 4p+1 .. 4p+4 of the frame's stream (edge, hole, then the
// two of RandomStream::Normal), so any range of rows can be drawn alone. The normal comes from the
// series above wherever its counts round as libm's would: where the series value lands farther
// than the bound from a rounding boundary (a half count). Elsewhere, and only there, from libm.
// `scratch`: two rows' worth of doubles (2 x width).
void AddNoise(const DepthNoise& noise, const models::CameraModel& k, const cv::Mat& clean, int row_begin, int row_end,
              double* scratch, cv::Mat* depth) {
  const int w = k.width_px, h = k.height_px;
  const std::uint64_t key = models::HashKeys(noise.seed, 0xde97);
  models::RandomStream rng(key);
  for (std::int64_t i = 0; i < 4 * static_cast<std::int64_t>(row_begin) * w; ++i) rng.NextU64();  // a counter step
  const auto jump = static_cast<int>(std::round(noise.edge_jump_m / k.depth_unit_m));
  double* factor_a = scratch;      // u1, then -2 log u1
  double* factor_b = scratch + w;  // u2, then cos(2 pi u2)
  for (int y = row_begin; y < row_end; ++y) {
    const std::uint16_t* row = clean.ptr<std::uint16_t>(y);
    const std::uint16_t* up = y > 0 ? clean.ptr<std::uint16_t>(y - 1) : nullptr;
    const std::uint16_t* down = y + 1 < h ? clean.ptr<std::uint16_t>(y + 1) : nullptr;
    std::uint16_t* d = depth->ptr<std::uint16_t>(y);
    // Holes, and the normal's uniforms elsewhere (a draw left unused is only skipped).
    for (int x = 0; x < w; ++x) {
      const int v = row[x];
      const bool edge = (x + 1 < w && std::abs(row[x + 1] - v) > jump) || (x > 0 && std::abs(row[x - 1] - v) > jump) ||
                        (down != nullptr && std::abs(down[x] - v) > jump) ||
                        (up != nullptr && std::abs(up[x] - v) > jump);
      const bool edge_hole = edge ? rng.Uniform() < noise.edge_dropout_probability : (rng.NextU64(), false);
      const bool random_hole = rng.Uniform() < noise.random_dropout_probability;
      const bool hole = edge_hole || random_hole || v == 0;
      d[x] = static_cast<std::uint16_t>(hole ? 0 : v);
      if (hole) {
        rng.NextU64();
        rng.NextU64();
        factor_a[x] = 1.0;
        factor_b[x] = 0.0;
        continue;
      }
      factor_a[x] = 1.0 - rng.Uniform();  // as RandomStream::Normal draws them
      factor_b[x] = rng.Uniform();
    }
    for (int x = 0; x < w; ++x) SeriesNormalFactors(factor_a[x], factor_b[x], &factor_a[x], &factor_b[x]);
    // The measured depth of the pixels that are not holes.
    for (int x = 0; x < w; ++x) {
      if (d[x] == 0) continue;
      const double z = d[x] * k.depth_unit_m;
      const double sigma = noise.sigma_base_m + noise.sigma_quadratic_per_m * z * z;
      const double counts = (z + sigma * (std::sqrt(factor_a[x]) * factor_b[x])) / k.depth_unit_m;
      // How far libm's counts can be from these (|normal| < 10, rounding of both evaluations).
      const double margin = (2.0 * sigma * kNormalError + 0x1p-44 * (z + 10.0 * sigma)) / k.depth_unit_m;
      const bool near_half = counts >= 1.0 && counts < 65535.0 &&
                             std::abs(counts - static_cast<double>(static_cast<std::int64_t>(counts)) - 0.5) <= margin;
      if (!near_half) {
        d[x] = ToCounts(counts, 1.0);
        continue;
      }
      const double n = ExactNormal(key, static_cast<std::int64_t>(y) * w + x);
      d[x] = ToCounts((z + sigma * n) / k.depth_unit_m, 1.0);
    }
  }
}

// The colour error over rows [row_begin, row_end): brightness scaled by the lamp's falloff, then
// Gaussian noise per channel. Row y draws from its own stream, so any range of rows can be drawn
// alone.
void AddColourNoise(const ColourNoise& noise, const models::CameraModel& k, int row_begin, int row_end, cv::Mat* rgb) {
  const double corner_r2 =
      std::pow(std::max(k.cx_px, k.width_px - k.cx_px), 2) + std::pow(std::max(k.cy_px, k.height_px - k.cy_px), 2);
  for (int y = row_begin; y < row_end; ++y) {
    models::RandomStream rng(models::HashKeys(noise.seed, 0xc01d, static_cast<std::uint64_t>(y)));
    cv::Vec3b* row = rgb->ptr<cv::Vec3b>(y);
    for (int x = 0; x < k.width_px; ++x) {
      const double r2 = (x - k.cx_px) * (x - k.cx_px) + (y - k.cy_px) * (y - k.cy_px);
      const double gain = 1.0 - noise.corner_falloff * r2 / corner_r2;
      for (int c = 0; c < 3; ++c) {
        const double v = row[x][c] * gain + noise.sigma_counts * rng.Normal();
        row[x][c] = static_cast<std::uint8_t>(std::lround(std::clamp(v, 0.0, 255.0)));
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
  b.cross_section_B =
      models::Footprint(models::ConvexPolygon::Box(Vec2::Zero(), half_extents_m.x(), half_extents_m.y()));
  b.height_m = 2.0 * half_extents_m.z();
  b.X_WB = X_WB;
  b.rgb = rgb;
  return b;
}

SceneRenderer::SceneRenderer(const CameraConfig& camera, const models::HeightmapGrid& grid)
    : camera_(camera), grid_(grid) {}

RgbdFrame SceneRenderer::RenderRgbd(std::span<const RenderBody> bodies) {
  RgbdFrame frame;
  RenderRgbd(bodies, &frame);
  return frame;
}

void SceneRenderer::RenderRgbd(std::span<const RenderBody> bodies, RgbdFrame* frame) {
  BeginRgbd(bodies, frame);
  for (int band = 0; band < bands(); ++band) RasterBand(band, frame);
  for (int band = 0; band < bands(); ++band) NoiseBand(band, frame);
}

int SceneRenderer::bands() const { return (camera_.model.height_px + kBandRows - 1) / kBandRows; }

void SceneRenderer::BeginRgbd(std::span<const RenderBody> bodies, RgbdFrame* frame) {
  const models::CameraModel& k = camera_.model;
  key_.create(k.height_px, k.width_px, CV_64FC1);
  clean_.create(k.height_px, k.width_px, CV_16UC1);
  scratch_.create(bands(), 2 * k.width_px, CV_64FC1);
  frame->camera = camera_;
  frame->rgb.create(k.height_px, k.width_px, CV_8UC3);
  frame->depth.create(k.height_px, k.width_px, CV_16UC1);

  // Scene triangles: a table larger than the view, then every body.
  tris_.clear();
  const cv::Vec3b table = Shade(kTableRgb, Eigen::Vector3d::UnitZ());
  const Eigen::Vector3d c00(-1.5, -2.0, 0.0), c10(2.5, -2.0, 0.0), c11(2.5, 2.0, 0.0), c01(-1.5, 2.0, 0.0);
  tris_.push_back({{c00, c10, c11}, table});
  tris_.push_back({{c00, c11, c01}, table});
  for (const RenderBody& body : bodies) Triangulate(body, &tris_);

  // Perspective projection of those wholly in front of the camera; the key is -1/z, which is
  // linear in screen space.
  screen_.clear();
  const Eigen::Isometry3d X_CW = k.X_WC.inverse();
  for (const RenderTriangle& t : tris_) {
    RenderTriangle s{{}, t.colour};
    bool visible = true;
    for (int i = 0; i < 3; ++i) {
      const Eigen::Vector3d p_C = X_CW * t.p[static_cast<std::size_t>(i)];
      if (p_C.z() < 0.05) visible = false;
      s.p[static_cast<std::size_t>(i)] = {k.fx_px * p_C.x() / p_C.z() + k.cx_px, k.fy_px * p_C.y() / p_C.z() + k.cy_px,
                                          -1.0 / p_C.z()};
    }
    if (visible) screen_.push_back(s);
  }
}

void SceneRenderer::RasterBand(int band, RgbdFrame* frame) {
  const models::CameraModel& k = camera_.model;
  const int row_begin = band * kBandRows, row_end = std::min(k.height_px, row_begin + kBandRows);
  const cv::Range rows(row_begin, row_end);
  key_.rowRange(rows).setTo(kFar);
  frame->rgb.rowRange(rows).setTo(cv::Scalar(0, 0, 0));
  double* scratch = scratch_.ptr<double>(band);
  for (const RenderTriangle& s : screen_) Raster(s.p, s.colour, row_begin, row_end, scratch, &key_, &frame->rgb);
  // Depth in Z16 units, into the clean image when noise follows.
  cv::Mat& clean = camera_.noise.enabled ? clean_ : frame->depth;
  for (int y = row_begin; y < row_end; ++y) {
    const double* key_row = key_.ptr<double>(y);
    std::uint16_t* d = clean.ptr<std::uint16_t>(y);
    for (int x = 0; x < k.width_px; ++x) {
      const double z = key_row[x] < 0.0 ? -1.0 / key_row[x] : 0.0;
      d[x] = ToCounts(z / k.depth_unit_m, 0.0);
    }
  }
}

void SceneRenderer::NoiseBand(int band, RgbdFrame* frame) {
  const int row_begin = band * kBandRows, row_end = std::min(camera_.model.height_px, row_begin + kBandRows);
  if (camera_.noise.enabled) {
    AddNoise(camera_.noise, camera_.model, clean_, row_begin, row_end, scratch_.ptr<double>(band), &frame->depth);
  }
  if (camera_.colour_noise.enabled)
    AddColourNoise(camera_.colour_noise, camera_.model, row_begin, row_end, &frame->rgb);
}

void SceneRenderer::RenderHeightmap(std::span<const RenderBody> bodies, cv::Mat* height_m, cv::Mat* rgb) {
  // Orthographic view from above: screen x = column (world y), screen y = row (world x); the key
  // is minus the height, so the highest surface wins.
  key_.create(grid_.rows, grid_.cols, CV_64FC1);
  key_.setTo(0.0);
  rgb->create(grid_.rows, grid_.cols, CV_8UC3);
  rgb->setTo(Shade(kTableRgb, Eigen::Vector3d::UnitZ()));
  scratch_.create(1, 2 * grid_.cols, CV_64FC1);
  tris_.clear();
  for (const RenderBody& body : bodies) Triangulate(body, &tris_);
  const models::Workspace& ws = grid_.workspace;
  for (const RenderTriangle& t : tris_) {
    std::array<Eigen::Vector3d, 3> s;
    for (int i = 0; i < 3; ++i) {
      const Eigen::Vector3d& p = t.p[static_cast<std::size_t>(i)];
      s[static_cast<std::size_t>(i)] = {(p.y() - ws.y_min_m) / grid_.resolution_m,
                                        (p.x() - ws.x_min_m) / grid_.resolution_m, -p.z()};
    }
    Raster(s, t.colour, 0, grid_.rows, scratch_.ptr<double>(), &key_, rgb);
  }
  height_m->create(grid_.rows, grid_.cols, CV_32FC1);
  for (int r = 0; r < grid_.rows; ++r) {
    for (int c = 0; c < grid_.cols; ++c)
      height_m->at<float>(r, c) = static_cast<float>(std::max(0.0, -key_.at<double>(r, c)));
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
