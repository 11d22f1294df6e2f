#include "foresight/rt/safety.hpp"

#include <fcl/fcl.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <memory>
#include <vector>

namespace foresight::rt {
namespace {

using Box = fcl::Boxd;
using Transform = fcl::Transform3d;

struct Prism {
  int object;
  std::shared_ptr<fcl::Convexd> shape;
};

// Every observed object as prisms (one per convex part of its footprint), from the table up to
// its measured height.
std::vector<Prism> Prisms(const models::PlanarWorld& world) {
  std::vector<Prism> prisms;
  const int n_objects = std::min(world.state.num_objects, static_cast<int>(world.scene.objects.size()));
  for (int i = 0; i < n_objects; ++i) {
    const double h = world.scene.objects[static_cast<std::size_t>(i)].height_m;
    const models::Footprint footprint = models::WorldFootprint(world.scene, world.state, i);
    for (const models::ConvexPolygon& f : footprint.parts()) {
    const int n = f.size();
    auto vertices = std::make_shared<std::vector<fcl::Vector3d>>();
    for (int k = 0; k < n; ++k) vertices->emplace_back(f[k].x(), f[k].y(), 0.0);
    for (int k = 0; k < n; ++k) vertices->emplace_back(f[k].x(), f[k].y(), h);
    // Faces as FCL wants them: a count, then vertex indices, counter-clockwise seen from outside.
    auto faces = std::make_shared<std::vector<int>>();
    faces->push_back(n);
    for (int k = n - 1; k >= 0; --k) faces->push_back(k);  // bottom
    faces->push_back(n);
    for (int k = 0; k < n; ++k) faces->push_back(n + k);  // top
    for (int k = 0; k < n; ++k) {
      const int a = k, b = (k + 1) % n;
      faces->insert(faces->end(), {4, a, b, n + b, n + a});
    }
    prisms.push_back({i, std::make_shared<fcl::Convexd>(vertices, n + 2, faces)});
    }
  }
  return prisms;
}

// One gripper part: a box of `size` whose bottom centre is `offset` from the tool point (T).
struct Part {
  const char* name;
  Eigen::Vector3d size;
  Eigen::Vector3d offset;
};

std::vector<Part> GripperParts(const GripperGeometry& g, double opening_m, bool pads_only) {
  std::vector<Part> parts;
  const double pad_x = 0.5 * opening_m + 0.5 * g.pad_thickness_m;
  for (double side : {-1.0, 1.0}) parts.push_back({"pads", {g.pad_thickness_m, g.pad_width_m, g.pad_height_m}, {side * pad_x, 0, 0}});
  if (pads_only) return parts;
  const double finger_x = 0.5 * opening_m + 0.5 * g.finger_thickness_m;
  for (double side : {-1.0, 1.0}) {
    parts.push_back({"fingers", {g.finger_thickness_m, g.finger_width_m, g.finger_height_m}, {side * finger_x, 0, g.pad_height_m}});
  }
  parts.push_back({"body", {g.body_x_m, g.body_y_m, g.body_height_m}, {0, 0, g.pad_height_m + g.finger_height_m}});
  return parts;
}

class Sweep {
 public:
  Sweep(const models::PlanarWorld& world, const SafetyConfig& config) : world_(world), config_(config), prisms_(Prisms(world)) {}

  // The tool point from `a` to `b` (W, heights above the table) with the closing axis at `yaw`.
  // `may_touch(part, object)`: contacts allowed on this segment.
  template <class MayTouch>
  SafetyVerdict Line(const char* segment, const Eigen::Vector3d& a, const Eigen::Vector3d& b, double yaw, double opening_m,
                     bool pads_only, MayTouch may_touch) const {
    const int samples = std::max(1, static_cast<int>(std::ceil((b - a).norm() / config_.step_m)));
    const std::vector<Part> parts = GripperParts(config_.gripper, opening_m, pads_only);
    const Eigen::Matrix3d R = Eigen::AngleAxisd(yaw, Eigen::Vector3d::UnitZ()).toRotationMatrix();
    // One box per part and interval between samples, centred on the interval and grown by its
    // length along the motion (in the tool frame): together they cover the swept volume exactly
    // for these translations, and nothing beyond the segment's ends.
    const Eigen::Vector3d gap_T = (R.transpose() * (b - a) / samples).cwiseAbs();
    for (int s = 1; s <= samples; ++s) {
      const Eigen::Vector3d p = a + (b - a) * ((static_cast<double>(s) - 0.5) / samples);
      for (const Part& part : parts) {
        const Eigen::Vector3d size = part.size + gap_T;
        Box box(size.x(), size.y(), size.z());
        Transform X = Transform::Identity();
        X.linear() = R;
        X.translation() = p + R * (part.offset + Eigen::Vector3d(0, 0, 0.5 * part.size.z()));
        for (const Prism& prism : prisms_) {
          const int i = prism.object;
          if (may_touch(part.name, i)) continue;
          fcl::CollisionRequestd request;
          fcl::CollisionResultd result;
          if (fcl::collide(&box, X, prism.shape.get(), Transform::Identity(), request, result) > 0) {
            SafetyVerdict v;
            v.safe = false;
            v.segment = segment;
            v.part = part.name;
            v.object = i;
            v.object_height_m = world_.scene.objects[static_cast<std::size_t>(i)].height_m;
            return v;
          }
        }
      }
    }
    return {};
  }

 private:
  const models::PlanarWorld& world_;
  const SafetyConfig& config_;
  std::vector<Prism> prisms_;
};

}  // namespace

std::string SafetyVerdict::Describe() const {
  if (safe) return "safe";
  char line[160];
  std::snprintf(line, sizeof line, "%s: the %s would hit object %d (%.3f m tall)", segment.c_str(), part.c_str(), object,
                object_height_m);
  return line;
}

SafetyVerdict SafetyChecker::CheckPush(const models::PlanarWorld& world, const models::Push& push, double safe_height_m) const {
  const Sweep sweep(world, config_);
  const Eigen::Vector2d s = push.start_W, e = push.start_W + push.length_m * push.Direction();
  const Eigen::Vector3d top(s.x(), s.y(), safe_height_m), low(s.x(), s.y(), push.height_m);
  const Eigen::Vector3d end(e.x(), e.y(), push.height_m), lifted(e.x(), e.y(), safe_height_m);
  auto nothing = [](const char*, int) { return false; };
  auto pads_push = [](const char* part, int) { return std::string(part) == "pads"; };
  if (SafetyVerdict v = sweep.Line("push descent", top, low, push.direction_rad, 0.0, false, nothing); !v.safe) return v;
  if (SafetyVerdict v = sweep.Line("push line", low, end, push.direction_rad, 0.0, false, pads_push); !v.safe) return v;
  // The lift starts where the pushed objects now are: only the parts above the pads are judged
  // against the observed scene (the pads leave what they pushed).
  return sweep.Line("push lift", end, lifted, push.direction_rad, 0.0, false, pads_push);
}

SafetyVerdict SafetyChecker::CheckGrasp(const models::PlanarWorld& world, const models::Grasp& grasp, double safe_height_m,
                                        double grasp_height_m) const {
  const Sweep sweep(world, config_);
  const Eigen::Vector3d top(grasp.pose_W.x_m, grasp.pose_W.y_m, safe_height_m);
  const Eigen::Vector3d low(grasp.pose_W.x_m, grasp.pose_W.y_m, grasp_height_m);
  auto nothing = [](const char*, int) { return false; };
  return sweep.Line("grasp descent", top, low, grasp.pose_W.yaw_rad, grasp.opening_m, false, nothing);
}

}  // namespace foresight::rt
