#include "foresight/models/grasp_evaluator.hpp"

#include <algorithm>
#include <cmath>
#include <cstdint>

namespace foresight::models {
namespace {

// Extent of a footprint along unit axis u, relative to point o.
void Extent(const Footprint& f_W, const Vec2& o, const Vec2& u, double* lo, double* hi) {
  *lo = kInf, *hi = -kInf;
  for (const ConvexPolygon& p : f_W.parts()) {
    for (const Vec2& v : p.vertices()) {
      const double s = (v - o).dot(u);
      *lo = std::min(*lo, s), *hi = std::max(*hi, s);
    }
  }
}

// Extent along a of the part of a footprint inside the band |(p - o).b - b0| <= half (clipping
// every convex part to the band).
bool BandExtent(const Footprint& f_W, const Vec2& o, const Vec2& a, const Vec2& b, double b0, double half, double* lo,
                double* hi) {
  *lo = kInf, *hi = -kInf;
  for (const ConvexPolygon& p : f_W.parts()) {
    const int n = p.size();
    for (int i = 0; i < n; ++i) {
      const Vec2 r0 = p[i] - o, r1 = p[(i + 1) % n] - o;
      const double s0 = r0.dot(b) - b0, s1 = r1.dot(b) - b0;
      const double t0 = r0.dot(a), t1 = r1.dot(a);
      if (std::abs(s0) <= half) *lo = std::min(*lo, t0), *hi = std::max(*hi, t0);
      // Where the edge crosses the band's two lines.
      for (double line : {-half, half}) {
        if ((s0 - line) * (s1 - line) < 0.0) {
          const double t = t0 + (t1 - t0) * (line - s0) / (s1 - s0);
          *lo = std::min(*lo, t), *hi = std::max(*hi, t);
        }
      }
    }
  }
  return *lo <= *hi;
}

// Smallest separation between a rectangle (in the a-b frame at o) and any part of f_W.
double Clearance(const Footprint& f_W, const Vec2& o, double yaw, double a0, double a1, double b0, double half_b) {
  const Vec2 center_ab(0.5 * (a0 + a1), b0);
  const Pose2 X{o.x(), o.y(), yaw};
  const ConvexPolygon rect = ConvexPolygon::Box(center_ab, 0.5 * (a1 - a0), half_b).Transformed(X);
  double clearance = kInf;
  for (const ConvexPolygon& p : f_W.parts()) clearance = std::min(clearance, -PolygonOverlap(rect, p).depth_m);
  return clearance;
}

enum class Hold : std::uint8_t { kNone, kFace, kCorner };

// How a convex target squeezed along +u by a pad centred on the line o + t u holds on its +u side.
// Its extreme vertex meets the pad: with a long adjacent face nearly square to u the face turns
// flat on the pad; a corner of moderate angle between two faces turns into one of them; a curved
// side (a run of blunt vertices) holds only pressed where its normal is u, on the pad's centre
// line; a sharp corner, or one next to a curve, squirts out.
Hold HoldOnSide(const GraspConfig& config, const ConvexPolygon& p, const Vec2& o, const Vec2& u) {
  const int n = p.size();
  int i = 0;
  for (int k = 1; k < n; ++k) {
    if (p[k].dot(u) > p[i].dot(u)) i = k;
  }
  // Neighbours at least corner_edge_m away: a slightly tilted body's outline splits each corner
  // into two vertices a fraction of a millimetre apart.
  int j = (i + n - 1) % n, k = (i + 1) % n;
  for (int step = 2; step < n && (p[j] - p[i]).norm() < config.corner_edge_m; ++step) j = (i + n - step) % n;
  for (int step = 2; step < n && (p[k] - p[i]).norm() < config.corner_edge_m; ++step) k = (i + step) % n;
  const Vec2 in = p[i] - p[j], out = p[k] - p[i];
  const double square = std::cos(config.max_face_tilt_rad);
  // Outward normals of a counter-clockwise polygon's edges.
  auto flat_face = [&](const Vec2& e) {
    const double len = e.norm();
    return len >= config.min_face_length_m && Vec2(e.y(), -e.x()).dot(u) >= square * len;
  };
  if (flat_face(in) || flat_face(out)) return Hold::kFace;
  const double corner = std::acos(std::clamp(-in.normalized().dot(out.normalized()), -1.0, 1.0));
  if (corner < config.min_corner_angle_rad) return Hold::kNone;
  if (corner < config.curved_corner_angle_rad) {
    // A corner between a face and a curve (a half cylinder's) has no second face to turn onto.
    auto blunt = [&](int v) {
      const Vec2 a = (p[v] - p[(v + n - 1) % n]).normalized(), b = (p[(v + 1) % n] - p[v]).normalized();
      return std::acos(std::clamp(-a.dot(b), -1.0, 1.0)) >= config.curved_corner_angle_rad;
    };
    const bool borders_curve =
        (in.norm() < config.min_face_length_m && blunt(j)) || (out.norm() < config.min_face_length_m && blunt(k));
    return borders_curve ? Hold::kNone : Hold::kCorner;
  }
  const Vec2 b(-u.y(), u.x());
  return std::abs((p[i] - o).dot(b)) <= config.centre_line_tolerance_m ? Hold::kCorner : Hold::kNone;
}

enum class Squeeze : std::uint8_t { kSlips, kHolds, kFlat };

// Whether the squeeze of a convex target along axis a (pads centred on o + t a) holds. Corners on
// both sides turn the target until faces meet both pads (a box at any axis); a face against a
// corner or curve does not turn, and holds only if the squeeze passes through the centroid
// (reference world: a triangle gripped on base and apex 6 mm off it swings out on the lift).
// kFlat: faces meet both pads square, nothing has to turn.
Squeeze SqueezeOf(const GraspConfig& config, const ConvexPolygon& p, const Vec2& o, const Vec2& a) {
  const Hold plus = HoldOnSide(config, p, o, a), minus = HoldOnSide(config, p, o, -a);
  if (plus == Hold::kNone || minus == Hold::kNone) return Squeeze::kSlips;
  if (plus == Hold::kFace && minus == Hold::kFace) return Squeeze::kFlat;
  if (plus == minus) return Squeeze::kHolds;
  const Vec2 b(-a.y(), a.x());
  return std::abs((p.Centroid() - o).dot(b)) <= config.centre_line_tolerance_m ? Squeeze::kHolds : Squeeze::kSlips;
}

}  // namespace

GraspEvaluator::GraspEvaluator(const GraspConfig& config) : config_(config) {}

double GraspScoreAtClearance(const GraspConfig& config, double clearance_m) {
  if (clearance_m <= 0.0) return 0.0;
  const double x = std::min(1.0, clearance_m / config.sure_clearance_m);
  return x * x * (3.0 - 2.0 * x);
}

namespace {

// The footprints a grasp is checked against, placed once per evaluation.
struct Placed {
  Footprint target;
  Vec2 target_centroid = Vec2::Zero();  // area centroid, world frame
  bool round_target = false;            // a cylinder: pads off its centre line let it slip (Bullet)
  std::array<Footprint, kMaxObjects> others;
  std::array<Vec2, kMaxObjects> center;
  std::array<double, kMaxObjects> radius;
  int num_others = 0;
};

void Place(const PlanarScene& scene, const PlanarState& state, Placed* p) {
  const int t = scene.target;
  p->target = WorldFootprint(scene, state, t);
  Vec2 centroid = Vec2::Zero();
  double area = 0.0;
  for (const ConvexPolygon& part : p->target.parts()) centroid += part.Area() * part.Centroid(), area += part.Area();
  p->target_centroid = centroid / area;
  p->round_target = scene.objects[static_cast<std::size_t>(t)].symmetry_order == 0;
  p->num_others = 0;
  for (int j = 0; j < state.num_objects; ++j) {
    const auto k = static_cast<std::size_t>(j);
    if (j == t || (state.flags[k] & kRemoved) || scene.objects[k].resting_on == t) continue;
    const auto o = static_cast<std::size_t>(p->num_others++);
    p->others[o] = WorldFootprint(scene, state, j);
    p->center[o] = state.pose(j).Translation();
    p->radius[o] = scene.objects[k].bounding_radius_m;
  }
}

Grasp ScorePlaced(const GraspConfig& config, const Placed& placed, const Pose2& pose_W) {
  Grasp g;
  g.pose_W = pose_W;
  g.opening_m = config.max_opening_m;  // until the pre-shape is known: a grasp ruled out early stays executable
  const Footprint& target = placed.target;
  const Vec2 a(std::cos(pose_W.yaw_rad), std::sin(pose_W.yaw_rad)), b(-a.y(), a.x());
  const Vec2 o = pose_W.Translation();
  const double half_stroke = 0.5 * config.max_opening_m, half_pad = 0.5 * config.pad_width_m;

  // The target must fit the stroke and sit under both pads (which open symmetrically about o).
  double ta0, ta1, tb0, tb1;
  Extent(target, o, a, &ta0, &ta1);
  Extent(target, o, b, &tb0, &tb1);
  g.width_m = ta1 - ta0;
  if (ta0 < -half_stroke + config.width_margin_m || ta1 > half_stroke - config.width_margin_m) return g;
  const double overlap = std::min(tb1, half_pad) - std::max(tb0, -half_pad);
  if (overlap < config.min_pad_overlap_m) return g;
  double ua0, ua1;
  if (!BandExtent(target, o, a, b, 0.0, half_pad, &ua0, &ua1)) return g;
  if (!placed.round_target && target.parts().size() == 1) {
    const Squeeze squeeze = SqueezeOf(config, target.parts()[0], o, a);
    if (squeeze == Squeeze::kSlips) return g;
    g.pads_flat = squeeze == Squeeze::kFlat;
  }

  // Each pad sweeps from its open position to the target's surface in the band: nothing else
  // may be there, and the clearance to the nearest neighbour sets the score. The wider opening
  // is tried first; the narrower one only when that leaves less than narrow_below_clearance_m.
  auto half_open = [&](double margin) { return std::min(half_stroke, std::max(-ta0, ta1) + margin); };
  auto clearance_at = [&](double margin) {
    const double outer = half_open(margin) + config.pad_thickness_m;
    const double reach = outer + config.sure_clearance_m + half_pad;
    double clearance = kInf;
    for (int j = 0; j < placed.num_others; ++j) {
      const auto k = static_cast<std::size_t>(j);
      const double r = reach + placed.radius[k];
      if ((placed.center[k] - o).squaredNorm() > r * r) continue;
      clearance = std::min(clearance, Clearance(placed.others[k], o, pose_W.yaw_rad, ua1, outer, 0.0, half_pad));
      clearance = std::min(clearance, Clearance(placed.others[k], o, pose_W.yaw_rad, -outer, ua0, 0.0, half_pad));
      if (clearance <= 0.0) break;  // blocked: no need to look further
    }
    return clearance;
  };
  double margin = config.open_margin_m;
  g.clearance_m = clearance_at(margin);
  if (g.clearance_m < config.narrow_below_clearance_m && config.min_open_margin_m < config.open_margin_m) {
    const double narrow = clearance_at(config.min_open_margin_m);
    if (narrow > g.clearance_m) g.clearance_m = narrow, margin = config.min_open_margin_m;
  }
  g.opening_m = 2.0 * half_open(margin);
  if (g.clearance_m <= 0.0) return g;
  g.score = GraspScoreAtClearance(config, g.clearance_m);
  return g;
}

// Whether g beats best: a higher score; of equal feasible scores pads flat on faces (a body
// squeezed on its corners must turn on the pads first, and a cube gripped across its diagonal
// failed so in the reference world), then more clearance.
bool Better(const GraspConfig& config, const Grasp& g, const Grasp& best) {
  if (g.score != best.score) return g.score > best.score;
  if (config.prefer_pads_flat && g.feasible() && g.pads_flat != best.pads_flat) return g.pads_flat;
  return g.clearance_m > best.clearance_m;
}

Grasp BestForYawPlaced(const GraspConfig& config, const Placed& placed, double yaw_rad) {
  Grasp best;
  const Footprint& target = placed.target;
  const Vec2& centroid = placed.target_centroid;
  const Vec2 a(std::cos(yaw_rad), std::sin(yaw_rad)), b(-a.y(), a.x());
  double ta0, ta1;
  Extent(target, centroid, a, &ta0, &ta1);
  bool first = true;
  for (double offset : config.lateral_offsets_m) {
    if (placed.round_target && offset != 0.0) continue;
    // Centre the stroke on the target along the closing axis; shift the pads across it.
    const Vec2 c = centroid + 0.5 * (ta0 + ta1) * a + offset * b;
    const Grasp g = ScorePlaced(config, placed, {c.x(), c.y(), WrapAngle(yaw_rad)});
    if (first || Better(config, g, best)) best = g;
    first = false;
    if (best.score >= 1.0 && offset == 0.0) break;  // centred and sure: nothing scores higher
  }
  return best;
}

bool TargetGone(const PlanarScene& scene, const PlanarState& state) {
  return (state.flags[static_cast<std::size_t>(scene.target)] & (kRemoved | kOutOfWorkspace)) != 0;
}

}  // namespace

Grasp GraspEvaluator::Score(const PlanarScene& scene, const PlanarState& state, const Pose2& pose_W) const {
  if (TargetGone(scene, state)) return Grasp{pose_W};
  thread_local Placed placed;
  Place(scene, state, &placed);
  return ScorePlaced(config_, placed, pose_W);
}

Grasp GraspEvaluator::BestForYaw(const PlanarScene& scene, const PlanarState& state, double yaw_rad) const {
  if (TargetGone(scene, state)) return {};
  thread_local Placed placed;
  Place(scene, state, &placed);
  return BestForYawPlaced(config_, placed, yaw_rad);
}

Grasp GraspEvaluator::Evaluate(const PlanarScene& scene, const PlanarState& state) const {
  Grasp best;
  if (TargetGone(scene, state)) return best;
  thread_local Placed placed;
  Place(scene, state, &placed);
  const int distinct = std::max(1, config_.num_yaws / 2);
  for (int k = 0; k < distinct; ++k) {
    const Grasp g = BestForYawPlaced(config_, placed, state.pose(scene.target).yaw_rad + kPi * k / distinct);
    if (k == 0 || Better(config_, g, best)) best = g;
  }
  return best;
}

}  // namespace foresight::models
