#include "foresight/models/push_model.hpp"

#include <algorithm>
#include <array>
#include <cassert>
#include <cmath>
#include <stdexcept>

namespace foresight::models {
namespace {

constexpr int kMaxSceneVertices = 2048;
constexpr int kMaxParts = kMaxObjects * kMaxFootprintParts;
constexpr int kMaxContacts = 160;
constexpr int kPusher = -1;

Vec2 Perp(const Vec2& v) { return {-v.y(), v.x()}; }

// A convex polygon as a view on vertices (counter-clockwise), the outward unit normals of its
// edges (edge i runs from vertex i to i+1) and a bounding circle.
struct PolyView {
  const Vec2* v;
  const Vec2* normal;
  int n;
  Vec2 center;
  double radius;
  const Vec2& operator[](int i) const { return v[i]; }
};

// Fills unit outward edge normals of a CCW polygon.
void EdgeNormals(const Vec2* v, int n, Vec2* normal) {
  for (int i = 0; i < n; ++i) {
    const Vec2 e = v[(i + 1) % n] - v[i];
    const double len = e.norm();
    normal[i] = len > 1e-12 ? Vec2(e.y() / len, -e.x() / len) : Vec2::UnitX();
  }
}

// A view with normals and bounding circle computed into the given storage.
PolyView MakeView(const Vec2* v, int n, Vec2* normal_storage) {
  EdgeNormals(v, n, normal_storage);
  PolyView view{v, normal_storage, n, Vec2::Zero(), 0.0};
  for (int i = 0; i < n; ++i) view.center += v[i];
  view.center /= n;
  for (int i = 0; i < n; ++i) view.radius = std::max(view.radius, (v[i] - view.center).norm());
  return view;
}

// Largest over a's edges of the smallest signed distance of b's vertices to that edge; stops
// early once it exceeds `stop` (the polygons are then farther apart than that). For each edge
// of a, b's deepest vertex is found by walking from the previous edge's (the edge normals turn
// monotonically around a convex polygon), so the cost is O(|a| + |b|) rather than O(|a| |b|).
double MaxSeparation(const PolyView& a, const PolyView& b, double stop, int* edge) {
  double best = -kInf;
  int j = -1;
  for (int i = 0; i < a.n; ++i) {
    const Vec2& n = a.normal[i];
    if (j < 0) {
      j = 0;
      for (int k = 1; k < b.n; ++k) {
        if (n.dot(b[k]) < n.dot(b[j])) j = k;
      }
    } else {
      for (int steps = 0; steps < b.n; ++steps) {
        const int next = j + 1 == b.n ? 0 : j + 1;
        if (n.dot(b[next]) < n.dot(b[j]) - 1e-15) {
          j = next;
        } else {
          break;
        }
      }
    }
    const double s = n.dot(b[j] - a[i]);
    if (s > best) best = s, *edge = i;
    if (best > stop) return best;
  }
  return best;
}

int Collide(const PolyView& a, const PolyView& b, double margin, ContactPoint out[2]) {
  if ((a.center - b.center).squaredNorm() > (a.radius + b.radius + margin) * (a.radius + b.radius + margin)) return 0;
  int edge_a = 0, edge_b = 0;
  const double sa = MaxSeparation(a, b, margin, &edge_a);
  if (sa > margin) return 0;
  const double sb = MaxSeparation(b, a, margin, &edge_b);
  if (sb > margin) return 0;
  // Reference face on the polygon with the larger separation (a unless b is clearly better).
  const bool flip = sb > sa + 1e-5;
  const PolyView& ref = flip ? b : a;
  const PolyView& inc = flip ? a : b;
  const int r = flip ? edge_b : edge_a;
  const Vec2 r1 = ref[r], r2 = ref[r + 1 == ref.n ? 0 : r + 1];
  const Vec2 n = ref.normal[r];
  const Vec2 t(-n.y(), n.x());
  // Incident edge: the one whose normal is most anti-parallel to n.
  int ie = 0;
  double min_dot = kInf;
  for (int i = 0; i < inc.n; ++i) {
    const double d = n.dot(inc.normal[i]);
    if (d < min_dot) min_dot = d, ie = i;
  }
  Vec2 v1 = inc[ie], v2 = inc[ie + 1 == inc.n ? 0 : ie + 1];
  // Clip the incident segment to the reference face's extent along t.
  const double lo = 0.0, hi = (r2 - r1).dot(t);
  double d1 = (v1 - r1).dot(t), d2 = (v2 - r1).dot(t);
  if ((d1 < lo && d2 < lo) || (d1 > hi && d2 > hi)) {
    // Incident edge beside the face: fall back to its vertex nearest the face.
    const Vec2 v =
        (d1 < lo ? std::abs(d1 - lo) : std::abs(d1 - hi)) < (d2 < lo ? std::abs(d2 - lo) : std::abs(d2 - hi)) ? v1 : v2;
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

// Separating-axis test over time: a(t) = a + t dir overlaps b for t in [*enter, *exit] (empty
// when enter > exit); t may be negative.
void SweepInterval(const PolyView& a, const Vec2& dir, const PolyView& b, double* enter, double* exit) {
  double t_enter = -kInf, t_exit = kInf;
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
    for (int i = 0; i < p->n; ++i) axis(p->normal[i]);
  }
  *enter = t_enter;
  *exit = t_exit;
}

double Sweep(const PolyView& a, const Vec2& dir, const PolyView& b) {
  double enter = 0.0, exit = 0.0;
  SweepInterval(a, dir, b, &enter, &exit);
  if (enter > exit || exit < 0.0) return kInf;
  return std::max(enter, 0.0);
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
  const int nx = CellCentresWithin(hi.x() - lo.x(), h), ny = CellCentresWithin(hi.y() - lo.y(), h);
  for (int ix = 0; ix < nx; ++ix) {
    for (int iy = 0; iy < ny; ++iy) {
      const Vec2 q = lo + h * Vec2(ix + 0.5, iy + 0.5);
      if (f.Contains(q)) sum += (q - about).norm(), ++n;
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
// Plain aggregate (no default member values): arrays of them are scratch that Predict fills,
// so declaring one costs nothing.
struct Contact {
  int a, b;           // body slots (a may be the pusher's slot)
  bool pusher;        // a is the pusher
  std::uint32_t key;  // identifies the feature pair across steps (for warm starting)
  Vec2 n;             // from a to b
  Vec2 p;             // contact point, world
  double gap;         // separation now; the step may close it but not go below zero
  double mu;
  double ra_n, ra_t, rb_n, rb_t;  // (p - cop) x n and x t for both bodies
  double k_n, k_t;                // effective compliances
  double lambda_n, lambda_t;
  bool active;        // active-set solver: normal constraint holds with equality
  std::int8_t slide;  // active-set solver: 0 sticking, +1/-1 friction at +/- mu * lambda_n
};

// Exact solve of the contact problem of one step (a linear complementarity problem with
// Coulomb friction) by active-set pivoting: guess which normals are active and which contacts
// slide (warm from the previous step), solve the equality system, fix the worst violation,
// repeat. Returns false when it does not settle or cycles (the caller then falls back to
// Gauss-Seidel).
// inv_w / inv_wc2: per-slot compliances (zero for static bodies and the pusher).
constexpr int kMaxActiveRows = 48;
constexpr int kMaxCachedContacts = 24;  // larger contact sets skip the coupling cache

double Coupling(const Contact& c1, bool t1, const Contact& c2, bool t2, const double* inv_w, const double* inv_wc2) {
  const Vec2 axis1 = t1 ? Perp(c1.n) : c1.n, axis2 = t2 ? Perp(c2.n) : c2.n;
  const double ra1 = t1 ? c1.ra_t : c1.ra_n, rb1 = t1 ? c1.rb_t : c1.rb_n;
  const double ra2 = t2 ? c2.ra_t : c2.ra_n, rb2 = t2 ? c2.rb_t : c2.rb_n;
  const double dot = axis1.dot(axis2);
  double k = 0.0;
  // Body b of row 1 with either body of row 2 (signs: +1 for b, -1 for a), then body a of row 1.
  if (c1.b == c2.b) k += inv_w[c1.b] * dot + inv_wc2[c1.b] * rb1 * rb2;
  if (c1.b == c2.a) k -= inv_w[c1.b] * dot + inv_wc2[c1.b] * rb1 * ra2;
  if (c1.a == c2.b) k -= inv_w[c1.a] * dot + inv_wc2[c1.a] * ra1 * rb2;
  if (c1.a == c2.a) k += inv_w[c1.a] * dot + inv_wc2[c1.a] * ra1 * ra2;
  return k;
}

// Gaussian elimination with partial pivoting on an n x n row-major system; false if singular.
bool SolveDense(double* K, double* rhs, int n) {
  for (int col = 0; col < n; ++col) {
    int pivot = col;
    for (int r = col + 1; r < n; ++r) {
      if (std::abs(K[r * n + col]) > std::abs(K[pivot * n + col])) pivot = r;
    }
    if (std::abs(K[pivot * n + col]) < 1e-14) return false;
    if (pivot != col) {
      for (int k = 0; k < n; ++k) std::swap(K[col * n + k], K[pivot * n + k]);
      std::swap(rhs[col], rhs[pivot]);
    }
    const double inv = 1.0 / K[col * n + col];
    for (int r = col + 1; r < n; ++r) {
      const double f = K[r * n + col] * inv;
      if (f == 0.0) continue;
      for (int k = col; k < n; ++k) K[r * n + k] -= f * K[col * n + k];
      rhs[r] -= f * rhs[col];
    }
  }
  for (int r = n - 1; r >= 0; --r) {
    double v = rhs[r];
    for (int k = r + 1; k < n; ++k) v -= K[r * n + k] * rhs[k];
    rhs[r] = v / K[r * n + r];
  }
  return true;
}

bool SolveActiveSet(Contact* contacts, int m, const double* inv_w, const double* inv_wc2, double step_m, int max_pivots,
                    Vec2* dp, double* dth) {
  constexpr double kRegularisation = 1e-10;
  std::array<int, kMaxActiveRows> var_contact;
  std::array<bool, kMaxActiveRows> var_tangent;
  std::array<double, kMaxActiveRows * kMaxActiveRows> K;
  std::array<double, kMaxActiveRows> rhs;
  // Active sets met so far, hashed: the pivoting rule is deterministic, so meeting one again
  // means it cycles and would never settle.
  std::array<std::uint64_t, kMaxContacts + 5> visited;
  max_pivots = std::min(max_pivots, static_cast<int>(visited.size()) - 1);
  // Couplings of rows (2 contact + tangent) computed in earlier pivots, kept for later ones: a
  // pivot changes the rows of one contact only.
  const int cached_rows = m <= kMaxCachedContacts ? 2 * m : 0;
  std::array<double, 4 * kMaxCachedContacts * kMaxCachedContacts> cache;
  std::array<bool, 4 * kMaxCachedContacts * kMaxCachedContacts> cached;
  std::fill_n(cached.begin(), cached_rows * cached_rows, false);
  auto coupling = [&](int c1, bool t1, int c2, bool t2) {
    if (cached_rows == 0) return Coupling(contacts[c1], t1, contacts[c2], t2, inv_w, inv_wc2);
    const std::size_t row = 2 * static_cast<std::size_t>(c1) + (t1 ? 1 : 0);
    const std::size_t k = row * static_cast<std::size_t>(cached_rows) + 2 * static_cast<std::size_t>(c2) + (t2 ? 1 : 0);
    if (!cached[k]) cache[k] = Coupling(contacts[c1], t1, contacts[c2], t2, inv_w, inv_wc2), cached[k] = true;
    return cache[k];
  };
  for (int pivot = 0; pivot <= max_pivots; ++pivot) {
    std::uint64_t hash = 14695981039346656037ull;  // FNV-1a over each contact's state
    for (int c = 0; c < m; ++c) {
      hash =
          (hash ^ static_cast<std::uint64_t>((contacts[c].active ? 4 : 0) + contacts[c].slide + 1)) * 1099511628211ull;
    }
    if (std::find(visited.begin(), visited.begin() + pivot, hash) != visited.begin() + pivot) return false;
    visited[static_cast<std::size_t>(pivot)] = hash;
    // Unknowns: the normal impulse of each active contact, the tangent one of each sticking one.
    int nv = 0;
    for (int c = 0; c < m; ++c) {
      if (!contacts[c].active || contacts[c].k_n <= 0.0) continue;
      if (nv + 2 > kMaxActiveRows) return false;
      var_contact[static_cast<std::size_t>(nv)] = c, var_tangent[static_cast<std::size_t>(nv++)] = false;
      if (contacts[c].slide == 0)
        var_contact[static_cast<std::size_t>(nv)] = c, var_tangent[static_cast<std::size_t>(nv++)] = true;
    }
    // Equations: zero normal gap for active contacts, zero tangential motion for sticking ones.
    for (int i = 0; i < nv; ++i) {
      const int c_i = var_contact[static_cast<std::size_t>(i)];
      const bool ti = var_tangent[static_cast<std::size_t>(i)];
      rhs[static_cast<std::size_t>(i)] = ti ? 0.0 : -contacts[c_i].gap;
      for (int j = 0; j < nv; ++j) {
        const int c_j = var_contact[static_cast<std::size_t>(j)];
        const Contact& cj = contacts[c_j];
        const bool tj = var_tangent[static_cast<std::size_t>(j)];
        double k = coupling(c_i, ti, c_j, tj);
        if (!tj && cj.slide != 0) k += cj.slide * cj.mu * coupling(c_i, ti, c_j, true);
        K[static_cast<std::size_t>(i) * nv + j] = k + (i == j ? kRegularisation : 0.0);
      }
    }
    if (nv > 0 && !SolveDense(K.data(), rhs.data(), nv)) return false;
    for (int c = 0; c < m; ++c) contacts[c].lambda_n = contacts[c].lambda_t = 0.0;
    for (int i = 0; i < nv; ++i) {
      Contact& ci = contacts[var_contact[static_cast<std::size_t>(i)]];
      (var_tangent[static_cast<std::size_t>(i)] ? ci.lambda_t : ci.lambda_n) = rhs[static_cast<std::size_t>(i)];
    }
    double scale = 1e-12;
    for (int c = 0; c < m; ++c) {
      Contact& ct = contacts[c];
      if (ct.active && ct.slide != 0) ct.lambda_t = ct.slide * ct.mu * ct.lambda_n;
      scale = std::max(scale, std::abs(ct.lambda_n));
    }
    // Body displacements of this solution, then the residual motion of every row, and the worst
    // violated condition (impulses relative to the largest, motions relative to the step).
    for (int c = 0; c < m; ++c) {
      const Contact& ct = contacts[c];
      dp[ct.a] = dp[ct.b] = Vec2::Zero();
      dth[ct.a] = dth[ct.b] = 0.0;
    }
    for (int c = 0; c < m; ++c) {
      const Contact& ct = contacts[c];
      if (ct.lambda_n == 0.0 && ct.lambda_t == 0.0) continue;
      const Vec2 f = ct.lambda_n * ct.n + ct.lambda_t * Perp(ct.n);
      dp[ct.b] += inv_w[ct.b] * f;
      dth[ct.b] += inv_wc2[ct.b] * (ct.lambda_n * ct.rb_n + ct.lambda_t * ct.rb_t);
      dp[ct.a] -= inv_w[ct.a] * f;
      dth[ct.a] -= inv_wc2[ct.a] * (ct.lambda_n * ct.ra_n + ct.lambda_t * ct.ra_t);
    }
    int worst = -1, fix = 0;
    double worst_v = 1e-6;
    for (int c = 0; c < m; ++c) {
      const Contact& ct = contacts[c];
      if (ct.k_n <= 0.0) continue;
      const Vec2 du = dp[ct.b] - dp[ct.a];
      const double wn = ct.gap + ct.n.dot(du) + dth[ct.b] * ct.rb_n - dth[ct.a] * ct.ra_n;
      const double wt = Perp(ct.n).dot(du) + dth[ct.b] * ct.rb_t - dth[ct.a] * ct.ra_t;
      auto consider = [&](double v, int what) {
        if (v > worst_v) worst_v = v, worst = c, fix = what;
      };
      if (ct.active) {
        consider(-ct.lambda_n / scale, 1);                                                      // pulling: release
        if (ct.slide == 0) consider((std::abs(ct.lambda_t) - ct.mu * ct.lambda_n) / scale, 2);  // outside the cone
        if (ct.slide != 0) consider(ct.slide * wt / step_m, 3);                                 // sliding the wrong way
      } else {
        consider(-wn / step_m, 4);  // penetrating: activate
      }
    }
    if (worst < 0) {
      // A body jammed between the pusher and a static wall (which must then move) or an
      // ill-conditioned system "solves" with absurd impulses: accept only impulses and motions
      // of the order of the step.
      for (int c = 0; c < m; ++c) {
        const Contact& ct = contacts[c];
        if (dp[ct.b].norm() > 3.0 * step_m + 0.005 || std::abs(dth[ct.b]) > 1.0) return false;
        if (std::abs(ct.lambda_n) + std::abs(ct.lambda_t) > 100.0 * step_m) return false;
      }
      return true;
    }
    Contact& ct = contacts[worst];
    if (fix == 1) ct.active = false, ct.slide = 0;
    if (fix == 2) ct.slide = static_cast<std::int8_t>(ct.lambda_t > 0.0 ? 1 : -1);
    if (fix == 3) ct.slide = 0;
    if (fix == 4) ct.active = true, ct.slide = 0;
  }
  return false;
}

}  // namespace

int CollidePolygons(const ConvexPolygon& a, const ConvexPolygon& b, double margin_m, ContactPoint out[2]) {
  std::array<Vec2, kMaxPolygonVertices> na, nb;
  return Collide(MakeView(a.vertices().data(), a.size(), na.data()), MakeView(b.vertices().data(), b.size(), nb.data()),
                 margin_m, out);
}

void SweepOverlapInterval(const ConvexPolygon& a, const Vec2& dir, const ConvexPolygon& b, double* enter,
                          double* exit) {
  std::array<Vec2, kMaxPolygonVertices> na, nb;
  SweepInterval(MakeView(a.vertices().data(), a.size(), na.data()), dir,
                MakeView(b.vertices().data(), b.size(), nb.data()), enter, exit);
}

double SweepDistance(const ConvexPolygon& a, const Vec2& dir, const ConvexPolygon& b) {
  std::array<Vec2, kMaxPolygonVertices> na, nb;
  return Sweep(MakeView(a.vertices().data(), a.size(), na.data()), dir,
               MakeView(b.vertices().data(), b.size(), nb.data()));
}

PushModel::PushModel(const PlanarScene& scene, const PushParams& params, const PusherGeometry& pusher,
                     const PushModelConfig& config)
    : params_(params), pusher_(pusher), config_(config) {
  Reset(scene);
}

void PushModel::Reset(const PlanarScene& scene) {
  if (scene.objects.size() > static_cast<std::size_t>(kMaxObjects)) {
    throw std::invalid_argument("PushModel: " + std::to_string(scene.objects.size()) + " objects, at most " +
                                std::to_string(kMaxObjects));
  }
  int vertices = 0;
  for (const ObjectModel& o : scene.objects) {
    for (const ConvexPolygon& p : o.footprint_B.parts()) vertices += p.size();
  }
  if (vertices > kMaxSceneVertices) {
    throw std::invalid_argument("PushModel: footprints have " + std::to_string(vertices) + " vertices, at most " +
                                std::to_string(kMaxSceneVertices));
  }
  // assign/clear keep capacity: a scene no larger than an earlier one allocates nothing.
  scene_.objects.assign(scene.objects.begin(), scene.objects.end());
  scene_.target = scene.target;
  scene_.workspace = scene.workspace;
  bodies_.clear();
  parts_B_.clear();
  vertices_B_.clear();
  normals_B_.clear();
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
    for (const ConvexPolygon& p : o.footprint_B.parts()) {
      PartModel pm;
      pm.first = static_cast<int>(vertices_B_.size());
      pm.count = p.size();
      std::array<Vec2, kMaxPolygonVertices> nrm;
      const PolyView view = MakeView(p.vertices().data(), p.size(), nrm.data());
      pm.center_B = view.center;
      pm.radius_m = view.radius;
      for (int k = 0; k < p.size(); ++k)
        vertices_B_.push_back(p[k]), normals_B_.push_back(nrm[static_cast<std::size_t>(k)]);
      parts_B_.push_back(pm);
    }
  }
}

void PushModel::Reserve(int objects, int vertices) {
  scene_.objects.reserve(static_cast<std::size_t>(objects));
  bodies_.reserve(static_cast<std::size_t>(objects));
  parts_B_.reserve(static_cast<std::size_t>(objects) * kMaxFootprintParts);
  vertices_B_.reserve(static_cast<std::size_t>(vertices));
  normals_B_.reserve(static_cast<std::size_t>(vertices));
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

  // World-frame vertices, normals and bounding circles of every part, recomputed when an object
  // moves.
  std::array<Vec2, kMaxSceneVertices> verts, normals;
  std::array<PolyView, kMaxParts> parts;
  std::array<int, kMaxObjects + 1> part_begin{};
  std::array<bool, kMaxObjects> dirty{};
  {
    int v = 0, p = 0;
    for (int i = 0; i < n; ++i) {
      part_begin[static_cast<std::size_t>(i)] = p;
      for (const ConvexPolygon& part : scene_.objects[static_cast<std::size_t>(i)].footprint_B.parts()) {
        parts[static_cast<std::size_t>(p++)] = {verts.data() + v, normals.data() + v, part.size(), Vec2::Zero(), 0.0};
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
    const int first = part_begin[static_cast<std::size_t>(i)];
    for (int k = first; k < part_begin[static_cast<std::size_t>(i) + 1]; ++k) {
      const PartModel& pm = parts_B_[static_cast<std::size_t>(k)];
      PolyView& view = parts[static_cast<std::size_t>(k)];
      Vec2* w = const_cast<Vec2*>(view.v);
      Vec2* wn = const_cast<Vec2*>(view.normal);
      for (int j = 0; j < pm.count; ++j) {
        const Vec2& b = vertices_B_[static_cast<std::size_t>(pm.first) + j];
        const Vec2& nb = normals_B_[static_cast<std::size_t>(pm.first) + j];
        w[j] = Vec2(c * b.x() - sn * b.y() + X.x_m, sn * b.x() + c * b.y() + X.y_m);
        wn[j] = Vec2(c * nb.x() - sn * nb.y(), sn * nb.x() + c * nb.y());
      }
      view.center =
          Vec2(c * pm.center_B.x() - sn * pm.center_B.y() + X.x_m, sn * pm.center_B.x() + c * pm.center_B.y() + X.y_m);
      view.radius = pm.radius_m;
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
  // Body slots of one step: moving objects and the static neighbours they may lean on (a static
  // slot has zero compliance and acts as a wall until the solver presses on it).
  // The last slot stands for the pusher: zero compliance and zero displacement, its prescribed
  // motion folded into each contact's gap.
  constexpr int kMaxSlots = kMaxIsland + kMaxObjects;
  constexpr int kPusherSlot = kMaxSlots;
  std::array<int, kMaxObjects> slot_of;     // object -> slot, or -1
  std::array<int, kMaxSlots + 1> slot_obj;  // slot -> object
  std::array<bool, kMaxSlots + 1> dynamic{};
  std::array<Vec2, kMaxSlots + 1> cop_W, dp;  // centre of pressure and its displacement this step
  std::array<double, kMaxSlots + 1> dtheta, inv_w, inv_wc2;
  dynamic[kPusherSlot] = true;
  cop_W[kPusherSlot] = dp[kPusherSlot] = Vec2::Zero();
  dtheta[kPusherSlot] = inv_w[kPusherSlot] = inv_wc2[kPusherSlot] = 0.0;
  // Impulses of the last step's active contacts, by feature key.
  struct Previous {
    std::uint32_t key;
    double lambda_n, lambda_t;
    std::int8_t slide;
  };
  std::array<Previous, kMaxContacts> previous;
  int num_previous = 0;
  double previous_step = config_.step_m;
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

  // The push in steps, then steps without pusher motion that relax what the last one left
  // overlapping (its linearised rotations): the first always, each further one only while the
  // one before started from an overlap deeper than the tolerance and still finds one.
  bool relaxing = false;
  int relax_steps = 0;
  double relax_depth = 0.0;  // deepest overlap the last relaxing step started from
  while (true) {
    if (travelled >= push.length_m - 1e-9) {
      if (outcome.steps == 0 || relax_steps >= config_.max_relax_steps) break;
      if (relaxing && relax_depth <= config_.relax_tolerance_m) break;
      relaxing = true;
    }
    const double step = relaxing ? 0.0 : std::min(config_.step_m, push.length_m - travelled);
    const Vec2 pusher_center = push.start_W + travelled * dir;
    const ConvexPolygon pusher_poly = PusherFootprint(pusher_center, push.direction_rad);
    std::array<Vec2, 4> pusher_normals;
    const PolyView pusher_view = MakeView(pusher_poly.vertices().data(), pusher_poly.size(), pusher_normals.data());
    const double margin = step + config_.contact_margin_m;
    const Vec2 pusher_dp = step * dir;

    slot_of.fill(-1);
    int num_slots = 0, num_dynamic = 0, num_contacts = 0;
    auto add_slot = [&](int obj) {
      const int slot = num_slots++;
      slot_of[static_cast<std::size_t>(obj)] = slot;
      slot_obj[static_cast<std::size_t>(slot)] = obj;
      dynamic[static_cast<std::size_t>(slot)] = false;
      cop_W[static_cast<std::size_t>(slot)] = s.pose(obj).Apply(bodies_[static_cast<std::size_t>(obj)].cop_B);
      dp[static_cast<std::size_t>(slot)] = Vec2::Zero();
      dtheta[static_cast<std::size_t>(slot)] = 0.0;
      inv_w[static_cast<std::size_t>(slot)] = inv_wc2[static_cast<std::size_t>(slot)] = 0.0;
      return slot;
    };
    // Effective compliances of a contact from its bodies' current compliances.
    auto refresh_contact = [&](Contact& ct) {
      const auto a = static_cast<std::size_t>(ct.a), b = static_cast<std::size_t>(ct.b);
      ct.k_n = inv_w[b] + inv_wc2[b] * ct.rb_n * ct.rb_n + inv_w[a] + inv_wc2[a] * ct.ra_n * ct.ra_n;
      ct.k_t = inv_w[b] + inv_wc2[b] * ct.rb_t * ct.rb_t + inv_w[a] + inv_wc2[a] * ct.ra_t * ct.ra_t;
    };
    // Contacts between polygon `pa` of slot/pusher `a` and object `b_obj` (given a slot if new).
    auto add_contacts = [&](int a, int part_a, const PolyView& pa, int b_obj, double m) {
      const auto [b0, b1] = object_parts(b_obj);
      for (int pb = b0; pb < b1; ++pb) {
        ContactPoint cp[2];
        const int k = Collide(pa, parts[static_cast<std::size_t>(pb)], m, cp);
        for (int c = 0; c < k && num_contacts < kMaxContacts; ++c) {
          if (slot_of[static_cast<std::size_t>(b_obj)] < 0) add_slot(b_obj);
          Contact& ct = contacts[static_cast<std::size_t>(num_contacts++)];
          ct.lambda_n = ct.lambda_t = ct.ra_n = ct.ra_t = 0.0;
          ct.slide = 0;
          ct.key = (static_cast<std::uint32_t>(part_a + 1) << 20) | (static_cast<std::uint32_t>(pb) << 8) |
                   static_cast<std::uint32_t>(c);
          ct.pusher = a == kPusher;
          ct.a = ct.pusher ? kPusherSlot : a;
          ct.b = slot_of[static_cast<std::size_t>(b_obj)];
          ct.n = cp[c].normal_ab;
          ct.p = cp[c].p_W;
          ct.gap = cp[c].separation_m;
          ct.mu = a == kPusher ? params_.pusher_object_friction : params_.object_object_friction;
          const Vec2 t = Perp(ct.n);
          const Vec2 rb = cp[c].p_W - cop_W[static_cast<std::size_t>(ct.b)];
          ct.rb_n = Cross(rb, ct.n);
          ct.rb_t = Cross(rb, t);
          if (a == kPusher) {
            ct.gap -= ct.n.dot(pusher_dp);  // the pusher's prescribed motion closes the gap
          } else {
            const Vec2 ra = cp[c].p_W - cop_W[static_cast<std::size_t>(a)];
            ct.ra_n = Cross(ra, ct.n);
            ct.ra_t = Cross(ra, t);
          }
          ct.active = ct.gap < 0.0;
          refresh_contact(ct);
        }
      }
    };
    // Contacts of one body pair that lie on one line (a straight face spanning several footprint
    // parts) reduce to the two extreme points: that constrains the same motions with far fewer
    // rows. Contacts [begin, num_contacts) all belong to the pair.
    auto prune_pair = [&](int begin) {
      std::array<bool, kMaxContacts> drop{};
      for (int i = begin; i < num_contacts; ++i) {
        if (drop[static_cast<std::size_t>(i)]) continue;
        const Contact& ci = contacts[static_cast<std::size_t>(i)];
        const Vec2 t = Perp(ci.n);
        int lo = i, hi = i;
        for (int j = i + 1; j < num_contacts; ++j) {
          const Contact& cj = contacts[static_cast<std::size_t>(j)];
          if (drop[static_cast<std::size_t>(j)] || ci.n.dot(cj.n) < 0.9998 || std::abs(ci.n.dot(cj.p - ci.p)) > 2e-4)
            continue;
          const double sj = t.dot(cj.p);
          if (sj < t.dot(contacts[static_cast<std::size_t>(lo)].p)) {
            if (lo != i) drop[static_cast<std::size_t>(lo)] = true;
            lo = j;
          } else if (sj > t.dot(contacts[static_cast<std::size_t>(hi)].p)) {
            if (hi != i) drop[static_cast<std::size_t>(hi)] = true;
            hi = j;
          } else {
            drop[static_cast<std::size_t>(j)] = true;
          }
        }
        if (lo != i && hi != i) drop[static_cast<std::size_t>(i)] = true;
      }
      int w = begin;
      for (int i = begin; i < num_contacts; ++i) {
        if (!drop[static_cast<std::size_t>(i)])
          contacts[static_cast<std::size_t>(w++)] = contacts[static_cast<std::size_t>(i)];
      }
      num_contacts = w;
    };
    // Makes an object's slot dynamic and collects its contacts with every not-yet-dynamic object.
    auto make_dynamic = [&](int obj) {
      if (num_dynamic >= kMaxIsland) {
        outcome.flags |= kPushIslandLimit;
        return false;
      }
      const int slot =
          slot_of[static_cast<std::size_t>(obj)] >= 0 ? slot_of[static_cast<std::size_t>(obj)] : add_slot(obj);
      const BodyModel& bm = bodies_[static_cast<std::size_t>(obj)];
      const double w = bm.inv_weight * std::max(speed_ratio[static_cast<std::size_t>(obj)], config_.min_speed_ratio);
      dynamic[static_cast<std::size_t>(slot)] = true;
      inv_w[static_cast<std::size_t>(slot)] = w;
      inv_wc2[static_cast<std::size_t>(slot)] = w / bm.c2_m2;
      ++num_dynamic;
      for (int c = 0; c < num_contacts; ++c) {
        Contact& ct = contacts[static_cast<std::size_t>(c)];
        if (ct.b == slot || ct.a == slot) refresh_contact(ct);
      }
      const auto [a0, a1] = object_parts(obj);
      for (int b = 0; b < n; ++b) {
        if (b == obj || !simulated[static_cast<std::size_t>(b)]) continue;
        const int sb = slot_of[static_cast<std::size_t>(b)];
        if (sb >= 0 && dynamic[static_cast<std::size_t>(sb)]) continue;  // done from b's side
        const double reach = bm.radius_m + bodies_[static_cast<std::size_t>(b)].radius_m + margin;
        if ((s.pose(obj).Translation() - s.pose(b).Translation()).squaredNorm() > reach * reach) continue;
        const int pair_begin = num_contacts;
        for (int pa = a0; pa < a1; ++pa) add_contacts(slot, pa, parts[static_cast<std::size_t>(pa)], b, margin);
        prune_pair(pair_begin);
      }
      return true;
    };

    // Objects touching the pusher start dynamic.
    for (int i = 0; i < n; ++i) {
      if (!pushable[static_cast<std::size_t>(i)]) continue;
      const double reach = pusher_radius + bodies_[static_cast<std::size_t>(i)].radius_m + margin;
      if ((s.pose(i).Translation() - pusher_center).squaredNorm() > reach * reach) continue;
      const int pair_begin = num_contacts;
      add_contacts(kPusher, -1, pusher_view, i, margin);
      prune_pair(pair_begin);
    }
    const int pusher_contacts = num_contacts;
    for (int c = 0; c < pusher_contacts; ++c) {
      const int obj = slot_obj[static_cast<std::size_t>(contacts[static_cast<std::size_t>(c)].b)];
      if (!dynamic[static_cast<std::size_t>(slot_of[static_cast<std::size_t>(obj)])]) make_dynamic(obj);
    }
    // Objects that moved in the last step start dynamic too (a chain stays one island), so the
    // step is not first solved against them as walls, and the relaxing step separates them all.
    if (num_dynamic > 0 || relaxing) {
      for (int i = 0; i < n; ++i) {
        const int slot = slot_of[static_cast<std::size_t>(i)];
        if (was_moving[static_cast<std::size_t>(i)] && (slot < 0 || !dynamic[static_cast<std::size_t>(slot)]))
          make_dynamic(i);
      }
    }

    // Free flight: jump to just before the next contact along the push.
    if (num_dynamic == 0 && relaxing) break;
    // Another relaxing step only while the last one left an overlap deeper than the tolerance.
    if (relaxing) {
      double deepest = 0.0;
      for (int c = 0; c < num_contacts; ++c) {
        const Contact& ct = contacts[static_cast<std::size_t>(c)];
        if (ct.k_n > 0.0) deepest = std::max(deepest, -ct.gap);
      }
      if (relax_steps > 0 && deepest <= config_.relax_tolerance_m) break;
      ++relax_steps;
      relax_depth = deepest;
    }
    if (num_dynamic == 0) {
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
      num_previous = 0;
      if (next >= remaining) break;
      travelled += std::max(next - config_.contact_margin_m, std::min(step, 1e-4));
      continue;
    }
    ++outcome.steps;

    // Projected Gauss-Seidel on contact displacements: no penetration, Coulomb cone. Static
    // neighbours the solution presses on become dynamic, and the solve continues (warm).
    auto relative = [&](const Contact& ct, const Vec2& axis, double rb, double ra) {
      const auto a = static_cast<std::size_t>(ct.a), b = static_cast<std::size_t>(ct.b);
      return axis.dot(dp[b] - dp[a]) + dtheta[b] * rb - dtheta[a] * ra;
    };
    auto apply = [&](const Contact& ct, const Vec2& axis, double rb, double ra, double impulse) {
      const auto a = static_cast<std::size_t>(ct.a), b = static_cast<std::size_t>(ct.b);
      dp[b] += inv_w[b] * impulse * axis;
      dtheta[b] += inv_wc2[b] * impulse * rb;
      dp[a] -= inv_w[a] * impulse * axis;
      dtheta[a] -= inv_wc2[a] * impulse * ra;
    };
    // Sweeps until the largest impulse change is a small share of the pusher's load.
    auto solve = [&](int iterations) {
      for (int it = 0; it < iterations; ++it) {
        double largest_change = 0.0, load = 0.0;
        for (int c = 0; c < num_contacts; ++c) {
          Contact& ct = contacts[static_cast<std::size_t>(c)];
          if (ct.k_n <= 0.0) continue;  // between two static bodies
          const Vec2 t = Perp(ct.n);
          // Normal: the approach may close the gap but not overlap.
          const double un = relative(ct, ct.n, ct.rb_n, ct.ra_n) + ct.gap;
          const double new_n = std::max(0.0, ct.lambda_n - un / ct.k_n);
          apply(ct, ct.n, ct.rb_n, ct.ra_n, new_n - ct.lambda_n);
          largest_change = std::max(largest_change, std::abs(new_n - ct.lambda_n));
          ct.lambda_n = new_n;
          // Tangent: stick if the cone allows, else slide on its edge.
          const double ut = relative(ct, t, ct.rb_t, ct.ra_t);
          const double limit = ct.mu * ct.lambda_n;
          const double new_t = std::clamp(ct.lambda_t - ut / ct.k_t, -limit, limit);
          apply(ct, t, ct.rb_t, ct.ra_t, new_t - ct.lambda_t);
          largest_change = std::max(largest_change, std::abs(new_t - ct.lambda_t));
          ct.lambda_t = new_t;
          if (ct.pusher) load += ct.lambda_n;
        }
        if (largest_change <= config_.solver_tolerance * load) break;
      }
    };
    // Warm start from the previous step: which contacts were pressing and which slid. New
    // contacts start active when the step would close their gap.
    for (int c = 0; c < num_contacts; ++c) {
      Contact& ct = contacts[static_cast<std::size_t>(c)];
      ct.active = ct.gap < 0.0;
      for (int p = 0; p < num_previous; ++p) {
        if (previous[static_cast<std::size_t>(p)].key != ct.key) continue;
        ct.active = true;
        ct.slide = previous[static_cast<std::size_t>(p)].slide;
        ct.lambda_n = previous[static_cast<std::size_t>(p)].lambda_n * step / previous_step;
        ct.lambda_t = previous[static_cast<std::size_t>(p)].lambda_t * step / previous_step;
        break;
      }
    }
    // Solve exactly; static neighbours the solution presses on become dynamic and it is solved
    // again. Gauss-Seidel is the fallback when pivoting does not settle.
    // Whether a pressing contact touches a static slot (the island would grow).
    auto presses_static = [&]() {
      for (int c = 0; c < num_contacts; ++c) {
        const Contact& ct = contacts[static_cast<std::size_t>(c)];
        if (ct.lambda_n > 0.0 && (!dynamic[static_cast<std::size_t>(ct.a)] || !dynamic[static_cast<std::size_t>(ct.b)]))
          return true;
      }
      return false;
    };
    // Solves the step; true when it was left unsolved for the island to grow first.
    auto solve_step = [&](bool may_grow) {
      // A few warm Gauss-Seidel sweeps guess the active set; pivoting then makes it exact.
      for (int q = 0; q < num_slots; ++q)
        dp[static_cast<std::size_t>(q)] = Vec2::Zero(), dtheta[static_cast<std::size_t>(q)] = 0.0;
      for (int c = 0; c < num_contacts; ++c) {
        const Contact& ct = contacts[static_cast<std::size_t>(c)];
        if (ct.k_n <= 0.0 || (ct.lambda_n == 0.0 && ct.lambda_t == 0.0)) continue;
        apply(ct, ct.n, ct.rb_n, ct.ra_n, ct.lambda_n);
        apply(ct, Perp(ct.n), ct.rb_t, ct.ra_t, ct.lambda_t);
      }
      solve(config_.guess_iterations);
      for (int c = 0; c < num_contacts; ++c) {
        Contact& ct = contacts[static_cast<std::size_t>(c)];
        ct.active = ct.lambda_n > 0.0;
        const double edge = 0.999 * ct.mu * ct.lambda_n;
        ct.slide = static_cast<std::int8_t>(!ct.active ? 0 : ct.lambda_t >= edge ? 1 : ct.lambda_t <= -edge ? -1 : 0);
      }
      std::array<Vec2, kMaxSlots + 1> dp_gs = dp;
      std::array<double, kMaxSlots + 1> dtheta_gs = dtheta;
      std::array<double, kMaxContacts> lambda_n_gs, lambda_t_gs;
      for (int c = 0; c < num_contacts; ++c) {
        lambda_n_gs[static_cast<std::size_t>(c)] = contacts[static_cast<std::size_t>(c)].lambda_n;
        lambda_t_gs[static_cast<std::size_t>(c)] = contacts[static_cast<std::size_t>(c)].lambda_t;
      }
      int rows = 0;
      for (int c = 0; c < num_contacts; ++c) {
        const Contact& ct = contacts[static_cast<std::size_t>(c)];
        rows += ct.active ? (ct.slide == 0 ? 2 : 1) : 0;
      }
      if (rows <= config_.exact_max_rows &&
          SolveActiveSet(contacts.data(), num_contacts, inv_w.data(), inv_wc2.data(), std::max(step, 0.001),
                         num_contacts + 4, dp.data(), dtheta.data())) {
        dp[kPusherSlot] = Vec2::Zero();
        dtheta[kPusherSlot] = 0.0;
        return false;
      }
      // Pivoting did not settle: go on from the Gauss-Seidel guess. When that guess presses on a
      // static neighbour (typically a body jammed against it) the island grows first and the
      // step is solved again; otherwise Gauss-Seidel finishes it.
      dp = dp_gs;
      dtheta = dtheta_gs;
      for (int c = 0; c < num_contacts; ++c) {
        contacts[static_cast<std::size_t>(c)].lambda_n = lambda_n_gs[static_cast<std::size_t>(c)];
        contacts[static_cast<std::size_t>(c)].lambda_t = lambda_t_gs[static_cast<std::size_t>(c)];
      }
      if (may_grow && num_dynamic < kMaxIsland && presses_static()) return true;
      solve(config_.solver_iterations);
      return false;
    };
    bool unsolved = solve_step(true);
    for (int round = 0; round < kMaxIsland; ++round) {
      bool grew = false;
      for (int c = 0; c < num_contacts; ++c) {
        const Contact& ct = contacts[static_cast<std::size_t>(c)];
        if (ct.lambda_n <= 0.0) continue;
        for (int slot : {ct.a, ct.b}) {
          if (dynamic[static_cast<std::size_t>(slot)]) continue;
          grew |= make_dynamic(slot_obj[static_cast<std::size_t>(slot)]);
        }
      }
      if (!grew) break;
      unsolved = solve_step(round + 1 < kMaxIsland);
    }
    if (unsolved) solve(config_.solver_iterations);
    outcome.max_island = std::max(outcome.max_island, num_dynamic);

    // Integrate: each object turns about its centre of pressure and translates with it.
    double worst_overlap = 0.0;
    for (int c = 0; c < num_contacts; ++c) {
      const Contact& ct = contacts[static_cast<std::size_t>(c)];
      if (ct.k_n > 0.0) worst_overlap = std::min(worst_overlap, relative(ct, ct.n, ct.rb_n, ct.ra_n) + ct.gap);
    }
    if (worst_overlap < -0.001) outcome.flags |= kPushWedged;
    std::array<bool, kMaxObjects> moving{};
    for (int q = 0; q < num_slots; ++q) {
      if (!dynamic[static_cast<std::size_t>(q)]) continue;
      const int obj = slot_obj[static_cast<std::size_t>(q)];
      Pose2& X = s.pose(obj);
      const Vec2 c = cop_W[static_cast<std::size_t>(q)];
      const double th = dtheta[static_cast<std::size_t>(q)];
      const double cs = std::cos(th), sn = std::sin(th);
      const Vec2 r = X.Translation() - c;
      const Vec2 moved = c + dp[static_cast<std::size_t>(q)] + Vec2(cs * r.x() - sn * r.y(), sn * r.x() + cs * r.y());
      if (!relaxing) last_step_motion[static_cast<std::size_t>(obj)] = moved - X.Translation();
      X = {moved.x(), moved.y(), WrapAngle(X.yaw_rad + th)};
      dirty[static_cast<std::size_t>(obj)] = true;
      const double norm = std::sqrt(dp[static_cast<std::size_t>(q)].squaredNorm() +
                                    bodies_[static_cast<std::size_t>(obj)].c2_m2 * th * th);
      moving[static_cast<std::size_t>(obj)] = true;  // relaxing: stays in the island for the next one
      if (relaxing) continue;
      speed_ratio[static_cast<std::size_t>(obj)] = norm / step;
      was_moving[static_cast<std::size_t>(obj)] = norm > 1e-3 * step;
    }
    num_previous = 0;
    for (int c = 0; c < num_contacts; ++c) {
      const Contact& ct = contacts[static_cast<std::size_t>(c)];
      if (ct.lambda_n <= 0.0) continue;
      previous[static_cast<std::size_t>(num_previous++)] = {ct.key, ct.lambda_n, ct.lambda_t, ct.slide};
    }
    previous_step = std::max(step, 1e-6);
    // Objects no longer driven are at rest again.
    for (int i = 0; i < n; ++i) {
      if (!moving[static_cast<std::size_t>(i)]) {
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
