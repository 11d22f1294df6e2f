#include "foresight/models/push_model.hpp"

#include <algorithm>
#include <array>
#include <cassert>
#include <cmath>
#include <limits>
#include <stdexcept>

namespace foresight::models {
namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();
constexpr int kMaxSceneVertices = 2048;
constexpr int kMaxParts = kMaxObjects * kMaxFootprintParts;
constexpr int kMaxContacts = 160;
constexpr int kPusher = -1;

double Cross(const Vec2& a, const Vec2& b) { return a.x() * b.y() - a.y() * b.x(); }
Vec2 Perp(const Vec2& v) { return {-v.y(), v.x()}; }

// A convex polygon as a view on vertices (counter-clockwise).
struct PolyView {
  const Vec2* v = nullptr;
  int n = 0;
  const Vec2& operator[](int i) const { return v[i]; }
};

// Largest over a's edges of the smallest signed distance of b's vertices to that edge.
double MaxSeparation(const PolyView& a, const PolyView& b, int* edge) {
  double best = -kInf;
  for (int i = 0; i < a.n; ++i) {
    const Vec2 e = a[(i + 1) % a.n] - a[i];
    const double len = e.norm();
    if (len < 1e-12) continue;
    const Vec2 n(e.y() / len, -e.x() / len);
    double s = kInf;
    for (int j = 0; j < b.n; ++j) s = std::min(s, n.dot(b[j] - a[i]));
    if (s > best) best = s, *edge = i;
  }
  return best;
}

int Collide(const PolyView& a, const PolyView& b, double margin, ContactPoint out[2]) {
  int edge_a = 0, edge_b = 0;
  const double sa = MaxSeparation(a, b, &edge_a);
  if (sa > margin) return 0;
  const double sb = MaxSeparation(b, a, &edge_b);
  if (sb > margin) return 0;
  // Reference face on the polygon with the larger separation (a unless b is clearly better).
  const bool flip = sb > sa + 1e-5;
  const PolyView& ref = flip ? b : a;
  const PolyView& inc = flip ? a : b;
  const int r = flip ? edge_b : edge_a;
  const Vec2 r1 = ref[r], r2 = ref[(r + 1) % ref.n];
  const Vec2 t = (r2 - r1).normalized();
  const Vec2 n(t.y(), -t.x());
  // Incident edge: the one whose normal is most anti-parallel to n.
  int ie = 0;
  double min_dot = kInf;
  for (int i = 0; i < inc.n; ++i) {
    const Vec2 e = inc[(i + 1) % inc.n] - inc[i];
    const double d = n.dot(Perp(e) * -1.0);  // outward normal of a CCW edge is (e.y, -e.x) = -Perp(e)
    const double len = e.norm();
    if (len < 1e-12) continue;
    if (d / len < min_dot) min_dot = d / len, ie = i;
  }
  Vec2 v1 = inc[ie], v2 = inc[(ie + 1) % inc.n];
  // Clip the incident segment to the reference face's extent along t.
  const double lo = 0.0, hi = (r2 - r1).dot(t);
  double d1 = (v1 - r1).dot(t), d2 = (v2 - r1).dot(t);
  if ((d1 < lo && d2 < lo) || (d1 > hi && d2 > hi)) {
    // Incident edge beside the face: fall back to its vertex nearest the face.
    const Vec2 v = (d1 < lo ? std::abs(d1 - lo) : std::abs(d1 - hi)) < (d2 < lo ? std::abs(d2 - lo) : std::abs(d2 - hi)) ? v1 : v2;
    v1 = v2 = v;
    d1 = d2 = std::clamp((v - r1).dot(t), lo, hi);
  }
  auto clip = [&](Vec2& p, double dp, const Vec2& q, double dq) {
    if (dp < lo && dq != dp) p = p + (q - p) * ((lo - dp) / (dq - dp));
    if (dp > hi && dq != dp) p = p + (q - p) * ((hi - dp) / (dq - dp));
  };
  const Vec2 o1 = v1, o2 = v2;
  clip(v1, d1, o2, d2);
  clip(v2, d2, o1, d1);
  const bool single = (v2 - v1).squaredNorm() < 1e-14;
  int count = 0;
  for (const Vec2& v : {v1, v2}) {
    if (count == 1 && single) break;
    const double s = n.dot(v - r1);
    if (s > margin) continue;
    ContactPoint& c = out[count++];
    c.normal_ab = flip ? Vec2(-n) : n;
    c.separation_m = s;
    c.p_W = v - 0.5 * s * n;
  }
  return count;
}

double Sweep(const PolyView& a, const Vec2& dir, const PolyView& b) {
  // Separating-axis test over time: a(t) = a + t dir overlaps b where every axis's interval does.
  double t_enter = 0.0, t_exit = kInf;
  auto axis = [&](const Vec2& n) {
    double amin = kInf, amax = -kInf, bmin = kInf, bmax = -kInf;
    for (int i = 0; i < a.n; ++i) amin = std::min(amin, n.dot(a[i])), amax = std::max(amax, n.dot(a[i]));
    for (int i = 0; i < b.n; ++i) bmin = std::min(bmin, n.dot(b[i])), bmax = std::max(bmax, n.dot(b[i]));
    const double speed = n.dot(dir);
    if (std::abs(speed) < 1e-12) {
      if (amax < bmin || amin > bmax) t_enter = kInf;
      return;
    }
    double t0 = (bmin - amax) / speed, t1 = (bmax - amin) / speed;
    if (t0 > t1) std::swap(t0, t1);
    t_enter = std::max(t_enter, t0);
    t_exit = std::min(t_exit, t1);
  };
  for (const PolyView* p : {&a, &b}) {
    for (int i = 0; i < p->n; ++i) {
      const Vec2 e = (*p)[(i + 1) % p->n] - (*p)[i];
      if (e.squaredNorm() < 1e-24) continue;
      axis(Vec2(e.y(), -e.x()).normalized());
    }
  }
  return t_enter <= t_exit ? t_enter : kInf;
}

// Uniform-pressure mean distance from `about` over a footprint (the torsion radius of a flat
// block under uniform pressure), by sampling a fine grid.
double UniformTorsionRadius(const Footprint& f, const Vec2& about) {
  Vec2 lo(kInf, kInf), hi(-kInf, -kInf);
  for (const ConvexPolygon& p : f.parts()) {
    for (const Vec2& v : p.vertices()) lo = lo.cwiseMin(v), hi = hi.cwiseMax(v);
  }
  const double h = std::max(hi.x() - lo.x(), hi.y() - lo.y()) / 60.0;
  double sum = 0.0;
  int n = 0;
  for (double x = lo.x() + 0.5 * h; x < hi.x(); x += h) {
    for (double y = lo.y() + 0.5 * h; y < hi.y(); y += h) {
      if (f.Contains(Vec2(x, y))) sum += (Vec2(x, y) - about).norm(), ++n;
    }
  }
  return n > 0 ? sum / n : 0.01;
}

Vec2 FootprintCentroid(const Footprint& f) {
  Vec2 c = Vec2::Zero();
  double area = 0.0;
  for (const ConvexPolygon& p : f.parts()) c += p.Area() * p.Centroid(), area += p.Area();
  return area > 0.0 ? Vec2(c / area) : Vec2::Zero();
}

// A contact constraint between island body a (or the pusher) and island body b.
struct Contact {
  int a = kPusher, b = 0;
  Vec2 n = Vec2::UnitX();   // from a to b
  double gap = 0.0;         // separation now; the step may close it but not go below zero
  double mu = 0.0;
  double ra_n = 0, ra_t = 0, rb_n = 0, rb_t = 0;  // (p - cop) x n and x t for both bodies
  double k_n = 0, k_t = 0;  // effective compliances
  double lambda_n = 0, lambda_t = 0;
};

}  // namespace

int CollidePolygons(const ConvexPolygon& a, const ConvexPolygon& b, double margin_m, ContactPoint out[2]) {
  return Collide({a.vertices().data(), a.size()}, {b.vertices().data(), b.size()}, margin_m, out);
}

double SweepDistance(const ConvexPolygon& a, const Vec2& dir, const ConvexPolygon& b) {
  return Sweep({a.vertices().data(), a.size()}, dir, {b.vertices().data(), b.size()});
}

PushModel::PushModel(const PlanarScene& scene, const PushParams& params, const PusherGeometry& pusher,
                     const PushModelConfig& config)
    : scene_(scene), params_(params), pusher_(pusher), config_(config) {
  if (scene_.objects.size() > static_cast<std::size_t>(kMaxObjects)) {
    throw std::invalid_argument("PushModel: " + std::to_string(scene_.objects.size()) + " objects, at most " +
                                std::to_string(kMaxObjects));
  }
  int vertices = 0;
  for (const ObjectModel& o : scene_.objects) {
    BodyModel b;
    const Vec2 centroid = FootprintCentroid(o.footprint_B);
    const bool known = o.shape_class != ShapeClass::kUnknown && !o.tilted;
    if (known) {
      const ShapeFriction& f = params_.For(o.shape_class);
      b.cop_B = centroid + f.cop_offset_m;
      b.c2_m2 = f.torsion_radius_m * f.torsion_radius_m;
      b.inv_weight = 1.0 / f.friction_weight;
    } else {
      b.cop_B = centroid;
      const double c = params_.unknown_torsion_factor * UniformTorsionRadius(o.footprint_B, centroid);
      b.c2_m2 = c * c;
    }
    b.radius_m = o.footprint_B.BoundingRadius();
    bodies_.push_back(b);
    for (const ConvexPolygon& p : o.footprint_B.parts()) vertices += p.size();
  }
  if (vertices > kMaxSceneVertices) {
    throw std::invalid_argument("PushModel: footprints have " + std::to_string(vertices) + " vertices, at most " +
                                std::to_string(kMaxSceneVertices));
  }
}

ConvexPolygon PushModel::PusherFootprint(const Vec2& center_W, double direction_rad) const {
  const double grow = params_.pusher_inflation_m;
  return ConvexPolygon::Box(Vec2::Zero(), pusher_.half_length_m + grow, pusher_.half_width_m + grow)
      .Transformed({center_W.x(), center_W.y(), direction_rad});
}

PushOutcome PushModel::Predict(const PlanarState& in, const Push& push, PlanarState* out_state) const {
  PushOutcome outcome;
  const int n = in.num_objects;
  PlanarState s = in;
  const Vec2 dir = push.Direction();

  // Which objects take part: on the table and not carried by another. The pusher passes over
  // objects lower than its bottom.
  std::array<bool, kMaxObjects> simulated{}, pushable{};
  for (int i = 0; i < n; ++i) {
    const ObjectModel& o = scene_.objects[static_cast<std::size_t>(i)];
    simulated[static_cast<std::size_t>(i)] = (s.flags[static_cast<std::size_t>(i)] & kRemoved) == 0 && o.resting_on < 0;
    pushable[static_cast<std::size_t>(i)] = simulated[static_cast<std::size_t>(i)] && o.height_m > push.height_m;
  }

  // World-frame vertices of every part, recomputed when an object moves.
  std::array<Vec2, kMaxSceneVertices> verts;
  std::array<PolyView, kMaxParts> parts;
  std::array<int, kMaxObjects + 1> part_begin{};
  std::array<bool, kMaxObjects> dirty{};
  {
    int v = 0, p = 0;
    for (int i = 0; i < n; ++i) {
      part_begin[static_cast<std::size_t>(i)] = p;
      for (const ConvexPolygon& part : scene_.objects[static_cast<std::size_t>(i)].footprint_B.parts()) {
        parts[static_cast<std::size_t>(p++)] = {verts.data() + v, part.size()};
        v += part.size();
      }
      dirty[static_cast<std::size_t>(i)] = true;
    }
    part_begin[static_cast<std::size_t>(n)] = p;
  }
  auto refresh = [&](int i) {
    if (!dirty[static_cast<std::size_t>(i)]) return;
    const Pose2& X = s.pose(i);
    const double c = std::cos(X.yaw_rad), sn = std::sin(X.yaw_rad);
    const Footprint& f = scene_.objects[static_cast<std::size_t>(i)].footprint_B;
    for (int k = 0; k < f.num_parts(); ++k) {
      const ConvexPolygon& part = f.part(k);
      Vec2* w = const_cast<Vec2*>(parts[static_cast<std::size_t>(part_begin[static_cast<std::size_t>(i)] + k)].v);
      for (int j = 0; j < part.size(); ++j) {
        const Vec2& b = part[j];
        w[j] = Vec2(c * b.x() - sn * b.y() + X.x_m, sn * b.x() + c * b.y() + X.y_m);
      }
    }
    dirty[static_cast<std::size_t>(i)] = false;
  };
  auto object_parts = [&](int i) {
    refresh(i);
    return std::pair{part_begin[static_cast<std::size_t>(i)], part_begin[static_cast<std::size_t>(i) + 1]};
  };

  // Speed of each object in the last step relative to the pusher's (for reweighting).
  std::array<double, kMaxObjects> speed_ratio;
  speed_ratio.fill(1.0);
  std::array<Vec2, kMaxObjects> last_step_motion;
  for (auto& m : last_step_motion) m = Vec2::Zero();

  const double pusher_radius = std::hypot(pusher_.half_length_m, pusher_.half_width_m) + params_.pusher_inflation_m;
  double travelled = 0.0;
  std::array<Contact, kMaxContacts> contacts;
  std::array<int, kMaxObjects> island_of;   // object -> island slot, or -1
  std::array<int, kMaxIsland> island;       // slot -> object
  std::array<Vec2, kMaxIsland> cop_W, dp;   // centre of pressure and its displacement this step
  std::array<double, kMaxIsland> dtheta, inv_w, inv_wc2;
  // An object the pusher no longer drives slides on a little along its last motion.
  std::array<bool, kMaxObjects> was_moving{};
  auto slide_off = [&](int i) {
    if (!was_moving[static_cast<std::size_t>(i)]) return;
    was_moving[static_cast<std::size_t>(i)] = false;
    const Vec2 slide = params_.post_push_slide_m / config_.step_m * last_step_motion[static_cast<std::size_t>(i)];
    s.pose(i).x_m += slide.x();
    s.pose(i).y_m += slide.y();
    dirty[static_cast<std::size_t>(i)] = true;
  };

  while (travelled < push.length_m - 1e-9) {
    const double step = std::min(config_.step_m, push.length_m - travelled);
    const Vec2 pusher_center = push.start_W + travelled * dir;
    const ConvexPolygon pusher_poly = PusherFootprint(pusher_center, push.direction_rad);
    const PolyView pusher_view{pusher_poly.vertices().data(), pusher_poly.size()};
    const double margin = step + config_.contact_margin_m;

    // Contacts of the pusher, then of everything they touch (breadth first).
    island_of.fill(-1);
    int island_size = 0, num_contacts = 0;
    auto add_contacts = [&](int a, const PolyView& pa, int b_obj, double m) {
      const auto [b0, b1] = object_parts(b_obj);
      for (int pb = b0; pb < b1; ++pb) {
        ContactPoint cp[2];
        const int k = Collide(pa, parts[static_cast<std::size_t>(pb)], m, cp);
        for (int c = 0; c < k && num_contacts < kMaxContacts; ++c) {
          Contact& ct = contacts[static_cast<std::size_t>(num_contacts++)];
          ct = Contact{};
          ct.a = a;
          ct.b = b_obj;
          ct.n = cp[c].normal_ab;
          ct.gap = cp[c].separation_m;
          ct.mu = a == kPusher ? params_.pusher_object_friction : params_.object_object_friction;
          // Stash the point in ra_n/ra_t until the island is known.
          ct.ra_n = cp[c].p_W.x();
          ct.ra_t = cp[c].p_W.y();
        }
      }
    };
    auto join = [&](int obj) {
      if (island_of[static_cast<std::size_t>(obj)] >= 0) return true;
      if (island_size >= kMaxIsland) {
        outcome.flags |= kPushIslandLimit;
        return false;
      }
      island_of[static_cast<std::size_t>(obj)] = island_size;
      island[static_cast<std::size_t>(island_size++)] = obj;
      return true;
    };
    for (int i = 0; i < n; ++i) {
      if (!pushable[static_cast<std::size_t>(i)]) continue;
      const double reach = pusher_radius + bodies_[static_cast<std::size_t>(i)].radius_m + margin;
      if ((s.pose(i).Translation() - pusher_center).squaredNorm() > reach * reach) continue;
      const int before = num_contacts;
      add_contacts(kPusher, pusher_view, i, margin);
      if (num_contacts > before && !join(i)) num_contacts = before;
    }
    const double obj_margin = 1.5 * step + config_.contact_margin_m;
    for (int q = 0; q < island_size; ++q) {
      const int a = island[static_cast<std::size_t>(q)];
      const auto [a0, a1] = object_parts(a);
      for (int b = 0; b < n; ++b) {
        if (b == a || !simulated[static_cast<std::size_t>(b)]) continue;
        const int slot_b = island_of[static_cast<std::size_t>(b)];
        if (slot_b >= 0 && slot_b < q) continue;  // that pair was done from b's side
        const double reach = bodies_[static_cast<std::size_t>(a)].radius_m + bodies_[static_cast<std::size_t>(b)].radius_m + obj_margin;
        if ((s.pose(a).Translation() - s.pose(b).Translation()).squaredNorm() > reach * reach) continue;
        const int before = num_contacts;
        for (int pa = a0; pa < a1; ++pa) add_contacts(a, parts[static_cast<std::size_t>(pa)], b, obj_margin);
        if (num_contacts > before && !join(b)) num_contacts = before;
      }
    }

    // Free flight: jump to just before the next contact along the push.
    if (island_size == 0) {
      double next = kInf;
      const double remaining = push.length_m - travelled;
      for (int i = 0; i < n; ++i) {
        if (!pushable[static_cast<std::size_t>(i)]) continue;
        const Vec2 rel = s.pose(i).Translation() - pusher_center;
        const double reach = pusher_radius + bodies_[static_cast<std::size_t>(i)].radius_m;
        // Cull by the swept capsule of the rest of the push.
        const double along = std::clamp(rel.dot(dir), 0.0, remaining);
        if ((rel - along * dir).squaredNorm() > reach * reach) continue;
        for (int p = object_parts(i).first; p < object_parts(i).second; ++p) {
          next = std::min(next, Sweep(pusher_view, dir, parts[static_cast<std::size_t>(p)]));
        }
      }
      for (int i = 0; i < n; ++i) slide_off(i);
      if (next >= remaining) break;
      travelled += std::max(next - config_.contact_margin_m, std::min(step, 1e-4));
      continue;
    }
    outcome.max_island = std::max(outcome.max_island, island_size);
    ++outcome.steps;

    // Island bodies: centre of pressure in the world and reweighted metric.
    for (int q = 0; q < island_size; ++q) {
      const int obj = island[static_cast<std::size_t>(q)];
      const BodyModel& bm = bodies_[static_cast<std::size_t>(obj)];
      cop_W[static_cast<std::size_t>(q)] = s.pose(obj).Apply(bm.cop_B);
      dp[static_cast<std::size_t>(q)] = Vec2::Zero();
      dtheta[static_cast<std::size_t>(q)] = 0.0;
      const double w = bm.inv_weight * std::max(speed_ratio[static_cast<std::size_t>(obj)], config_.min_speed_ratio);
      inv_w[static_cast<std::size_t>(q)] = w;
      inv_wc2[static_cast<std::size_t>(q)] = w / bm.c2_m2;
    }
    const Vec2 pusher_dp = step * dir;
    for (int c = 0; c < num_contacts; ++c) {
      Contact& ct = contacts[static_cast<std::size_t>(c)];
      const Vec2 p(ct.ra_n, ct.ra_t);
      const Vec2 t = Perp(ct.n);
      ct.b = island_of[static_cast<std::size_t>(ct.b)];
      const int slot_b = ct.b;
      const Vec2 rb = p - cop_W[static_cast<std::size_t>(slot_b)];
      ct.rb_n = Cross(rb, ct.n);
      ct.rb_t = Cross(rb, t);
      ct.k_n = inv_w[static_cast<std::size_t>(slot_b)] + inv_wc2[static_cast<std::size_t>(slot_b)] * ct.rb_n * ct.rb_n;
      ct.k_t = inv_w[static_cast<std::size_t>(slot_b)] + inv_wc2[static_cast<std::size_t>(slot_b)] * ct.rb_t * ct.rb_t;
      if (ct.a == kPusher) {
        ct.ra_n = ct.ra_t = 0.0;
        // The pusher's prescribed motion closes the gap.
        ct.gap -= ct.n.dot(pusher_dp);
      } else {
        ct.a = island_of[static_cast<std::size_t>(ct.a)];
        const Vec2 ra = p - cop_W[static_cast<std::size_t>(ct.a)];
        ct.ra_n = Cross(ra, ct.n);
        ct.ra_t = Cross(ra, t);
        ct.k_n += inv_w[static_cast<std::size_t>(ct.a)] + inv_wc2[static_cast<std::size_t>(ct.a)] * ct.ra_n * ct.ra_n;
        ct.k_t += inv_w[static_cast<std::size_t>(ct.a)] + inv_wc2[static_cast<std::size_t>(ct.a)] * ct.ra_t * ct.ra_t;
      }
    }

    // Projected Gauss-Seidel on contact displacements: no penetration, Coulomb cone.
    auto relative = [&](const Contact& ct, const Vec2& axis, double rb, double ra) {
      const std::size_t b = static_cast<std::size_t>(ct.b);
      double u = axis.dot(dp[b]) + dtheta[b] * rb;
      if (ct.a != kPusher) {
        const std::size_t a = static_cast<std::size_t>(ct.a);
        u -= axis.dot(dp[a]) + dtheta[a] * ra;
      }
      return u;
    };
    auto apply = [&](const Contact& ct, const Vec2& axis, double rb, double ra, double impulse) {
      const std::size_t b = static_cast<std::size_t>(ct.b);
      dp[b] += inv_w[b] * impulse * axis;
      dtheta[b] += inv_wc2[b] * impulse * rb;
      if (ct.a != kPusher) {
        const std::size_t a = static_cast<std::size_t>(ct.a);
        dp[a] -= inv_w[a] * impulse * axis;
        dtheta[a] -= inv_wc2[a] * impulse * ra;
      }
    };
    for (int it = 0; it < config_.solver_iterations; ++it) {
      for (int c = 0; c < num_contacts; ++c) {
        Contact& ct = contacts[static_cast<std::size_t>(c)];
        const Vec2 t = Perp(ct.n);
        // Normal: the approach may close the gap but not overlap.
        const double un = relative(ct, ct.n, ct.rb_n, ct.ra_n) + ct.gap;
        const double new_n = std::max(0.0, ct.lambda_n - un / ct.k_n);
        apply(ct, ct.n, ct.rb_n, ct.ra_n, new_n - ct.lambda_n);
        ct.lambda_n = new_n;
        // Tangent: stick if the cone allows, else slide on its edge.
        const double ut = relative(ct, t, ct.rb_t, ct.ra_t);
        const double limit = ct.mu * ct.lambda_n;
        const double new_t = std::clamp(ct.lambda_t - ut / ct.k_t, -limit, limit);
        apply(ct, t, ct.rb_t, ct.ra_t, new_t - ct.lambda_t);
        ct.lambda_t = new_t;
      }
    }

    // Integrate: each object turns about its centre of pressure and translates with it.
    double worst_overlap = 0.0;
    for (int c = 0; c < num_contacts; ++c) {
      const Contact& ct = contacts[static_cast<std::size_t>(c)];
      worst_overlap = std::min(worst_overlap, relative(ct, ct.n, ct.rb_n, ct.ra_n) + ct.gap);
    }
    if (worst_overlap < -0.001) outcome.flags |= kPushWedged;
    for (int q = 0; q < island_size; ++q) {
      const int obj = island[static_cast<std::size_t>(q)];
      Pose2& X = s.pose(obj);
      const Vec2 c = cop_W[static_cast<std::size_t>(q)];
      const double th = dtheta[static_cast<std::size_t>(q)];
      const double cs = std::cos(th), sn = std::sin(th);
      const Vec2 r = X.Translation() - c;
      const Vec2 moved = c + dp[static_cast<std::size_t>(q)] + Vec2(cs * r.x() - sn * r.y(), sn * r.x() + cs * r.y());
      last_step_motion[static_cast<std::size_t>(obj)] = moved - X.Translation();
      X = {moved.x(), moved.y(), WrapAngle(X.yaw_rad + th)};
      dirty[static_cast<std::size_t>(obj)] = true;
      const double norm = std::sqrt(dp[static_cast<std::size_t>(q)].squaredNorm() +
                                    bodies_[static_cast<std::size_t>(obj)].c2_m2 * th * th);
      speed_ratio[static_cast<std::size_t>(obj)] = norm / step;
      was_moving[static_cast<std::size_t>(obj)] = norm > 1e-3 * step;
    }
    // Objects that fell out of the island are at rest again.
    for (int i = 0; i < n; ++i) {
      if (island_of[static_cast<std::size_t>(i)] < 0) {
        slide_off(i);
        speed_ratio[static_cast<std::size_t>(i)] = 1.0;
      }
    }
    travelled += step;
  }
  for (int i = 0; i < n; ++i) slide_off(i);

  // Objects resting on others ride along with their support.
  for (int i = 0; i < n; ++i) {
    const int support = scene_.objects[static_cast<std::size_t>(i)].resting_on;
    if (support < 0 || (s.flags[static_cast<std::size_t>(i)] & kRemoved)) continue;
    const Pose2& before = in.pose(support);
    const Vec2 rel = before.InverseApply(in.pose(i).Translation());
    const Vec2 p = s.pose(support).Apply(rel);
    s.pose(i) = {p.x(), p.y(), WrapAngle(in.pose(i).yaw_rad + s.pose(support).yaw_rad - before.yaw_rad)};
  }

  // Report what moved, what left the workspace, and what the model is unsure of.
  for (int i = 0; i < n; ++i) {
    const auto k = static_cast<std::size_t>(i);
    const Pose2& a = in.pose(i);
    const Pose2& b = s.pose(i);
    const bool moved = (b.Translation() - a.Translation()).norm() > config_.moved_distance_m ||
                       std::abs(WrapAngle(b.yaw_rad - a.yaw_rad)) > config_.moved_angle_rad;
    if (moved) {
      outcome.moved_mask |= 1u << i;
      const ObjectModel& o = scene_.objects[k];
      if (o.tilted) outcome.flags |= kPushTiltedMoved;
      for (int j = 0; j < n; ++j) {
        if (scene_.objects[static_cast<std::size_t>(j)].resting_on == i) outcome.flags |= kPushStackedMoved;
      }
      if (push.height_m > 0.6 * o.height_m) outcome.flags |= kPushTipping;
    }
    if ((s.flags[k] & kRemoved) == 0 && !scene_.workspace.Contains(b.Translation())) {
      s.flags[k] |= kOutOfWorkspace;
      outcome.left_mask |= 1u << i;
    }
  }
  *out_state = s;
  return outcome;
}

}  // namespace foresight::models
