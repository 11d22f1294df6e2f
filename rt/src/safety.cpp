#include "foresight/rt/safety.hpp"

#include <fcl/fcl.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdio>
#include <memory>
#include <string_view>
#include <vector>

namespace foresight::rt {
namespace {

using Box = fcl::Boxd;
using Transform = fcl::Transform3d;

struct Prism {
  int object;
  std::shared_ptr<fcl::Convexd> shape;
  Eigen::AlignedBox3d bounds;  // W, for the broad phase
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
      Eigen::AlignedBox3d bounds;
      for (int k = 0; k < n; ++k) vertices->emplace_back(f[k].x(), f[k].y(), 0.0);
      for (int k = 0; k < n; ++k) vertices->emplace_back(f[k].x(), f[k].y(), h);
      for (const fcl::Vector3d& v : *vertices) bounds.extend(v);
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
      prisms.push_back({i, std::make_shared<fcl::Convexd>(vertices, n + 2, faces), bounds});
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
  for (double side : {-1.0, 1.0})
    parts.push_back({"pads", {g.pad_thickness_m, g.pad_width_m, g.pad_height_m}, {side * pad_x, 0, 0}});
  if (pads_only) return parts;
  const double finger_x = 0.5 * opening_m + 0.5 * g.finger_thickness_m;
  for (double side : {-1.0, 1.0}) {
    parts.push_back(
        {"fingers", {g.finger_thickness_m, g.finger_width_m, g.finger_height_m}, {side * finger_x, 0, g.pad_height_m}});
  }
  parts.push_back({"body", {g.body_x_m, g.body_y_m, g.body_height_m}, {0, 0, g.pad_height_m + g.finger_height_m}});
  return parts;
}

// A box placed in W, and its bounds.
struct PlacedBox {
  Eigen::Vector3d size;
  Transform X;
  Eigen::AlignedBox3d Bounds() const {
    const Eigen::Vector3d half = 0.5 * (X.linear().cwiseAbs() * size);
    return {X.translation() - half, X.translation() + half};
  }
};

// The box `part` sweeps while the tool frame (z up) goes from X_a to X_b in a straight line:
// centred between its two places, in the end's orientation, grown by the move seen in that
// frame, and on every side by the turn's angle times the part's reach from the tool point plus
// `slack_m`. Exactly the swept volume for a translation, and nothing beyond its ends.
PlacedBox SweptBox(const Part& part, const Eigen::Isometry3d& X_a, const Eigen::Isometry3d& X_b, double slack_m) {
  const Eigen::Vector3d centre_T = part.offset + Eigen::Vector3d(0, 0, 0.5 * part.size.z());
  const Eigen::Vector3d c_a = X_a * centre_T, c_b = X_b * centre_T;
  const double turn_rad = Eigen::AngleAxisd(X_a.linear().transpose() * X_b.linear()).angle();
  const double reach_m = centre_T.norm() + 0.5 * part.size.norm();
  PlacedBox box;
  box.size = part.size + (X_b.linear().transpose() * (c_b - c_a)).cwiseAbs() +
             Eigen::Vector3d::Constant(2.0 * (turn_rad * reach_m + slack_m));
  box.X = Transform::Identity();
  box.X.linear() = X_b.linear();
  box.X.translation() = 0.5 * (c_a + c_b);
  return box;
}

SafetyVerdict Refusal(const models::PlanarWorld& world, const std::string& segment, const char* part, int object) {
  SafetyVerdict v;
  v.safe = false;
  v.segment = segment;
  v.part = part;
  v.object = object;
  if (object >= 0) v.object_height_m = world.scene.objects[static_cast<std::size_t>(object)].height_m;
  return v;
}

constexpr auto kNothing = [](int) { return false; };                    // no contact allowed
constexpr auto kTouchNothing = [](const char*, int) { return false; };  // ... for any gripper part

// The observed objects, to check shapes against.
class Scene {
 public:
  explicit Scene(const models::PlanarWorld& world) : world_(world), prisms_(Prisms(world)) {}
  const models::PlanarWorld& world() const { return world_; }

  // The first object `shape` at X (W) touches, skipping those `may_touch` allows; -1: none.
  template <class MayTouch>
  int Hit(const fcl::CollisionGeometryd& shape, const Transform& X, const Eigen::AlignedBox3d& bounds,
          MayTouch may_touch) const {
    for (const Prism& prism : prisms_) {
      if (!prism.bounds.intersects(bounds) || may_touch(prism.object)) continue;
      fcl::CollisionRequestd request;
      fcl::CollisionResultd result;
      if (fcl::collide(&shape, X, prism.shape.get(), Transform::Identity(), request, result) > 0) return prism.object;
    }
    return -1;
  }
  template <class MayTouch>
  int Hit(const PlacedBox& box, MayTouch may_touch) const {
    const Box shape(box.size.x(), box.size.y(), box.size.z());
    return Hit(shape, box.X, box.Bounds(), may_touch);
  }

 private:
  const models::PlanarWorld& world_;
  std::vector<Prism> prisms_;
};

class Sweep {
 public:
  Sweep(const models::PlanarWorld& world, const SafetyConfig& config) : scene_(world), config_(config) {}

  // The tool point from `a` to `b` (W, heights above the table) with the closing axis at `yaw`.
  // `may_touch(part, object)`: contacts allowed on this segment.
  template <class MayTouch>
  SafetyVerdict Line(const char* segment, const Eigen::Vector3d& a, const Eigen::Vector3d& b, double yaw,
                     double opening_m, bool pads_only, MayTouch may_touch) const {
    const int samples = std::max(1, static_cast<int>(std::ceil((b - a).norm() / config_.step_m)));
    const std::vector<Part> parts = GripperParts(config_.gripper, opening_m, pads_only);
    // One box per part and interval between samples: together they cover the swept volume.
    Eigen::Isometry3d X_a = Eigen::Isometry3d::Identity();
    X_a.linear() = Eigen::AngleAxisd(yaw, Eigen::Vector3d::UnitZ()).toRotationMatrix();
    X_a.translation() = a;
    for (int s = 1; s <= samples; ++s) {
      Eigen::Isometry3d X_b = X_a;
      X_b.translation() = a + (b - a) * (static_cast<double>(s) / samples);
      for (const Part& part : parts) {
        const int hit = scene_.Hit(SweptBox(part, X_a, X_b, 0.0), [&](int i) { return may_touch(part.name, i); });
        if (hit >= 0) return Refusal(scene_.world(), segment, part.name, hit);
      }
      X_a = X_b;
    }
    return {};
  }

 private:
  Scene scene_;
  const SafetyConfig& config_;
};

// The UR5e's links as capsules around the lines between its joints: each axis runs from a
// point `start_offset_m` along the z axis of DH frame `start_frame` to one `end_offset_m` along
// that of `end_frame` (the joint axes; frame 6 is the flange). The upper arm and the forearm sit
// off the DH plane along the joint axes by the UR5e's shoulder (0.138 m) and elbow (0.007 m)
// offsets (Universal Robots' ROS 2 description, config/ur5e/physical_parameters.yaml); the
// shoulder and elbow housings join them across. The base stands on the table and does not move:
// it is not checked; the shoulder above it turns about the base's axis 0.10 m above the table,
// and every link, the shoulder included, is held to the table check. Each axis is fixed in one
// link, so between two configurations no point of it moves farther than one of its ends.
struct Link {
  const char* name;
  int start_frame;
  double start_offset_m;
  int end_frame;
  double end_offset_m;
  double ArmGeometry::*radius_m;
};
constexpr double kShoulderOffset_m = 0.138, kElbowOffset_m = 0.007;
constexpr std::array<Link, 7> kLinks = {{
    {"shoulder", 1, 0.0, 1, kShoulderOffset_m, &ArmGeometry::shoulder_radius_m},
    {"upper arm", 1, kShoulderOffset_m, 2, kShoulderOffset_m, &ArmGeometry::upper_arm_radius_m},
    {"elbow", 2, kShoulderOffset_m, 2, kElbowOffset_m, &ArmGeometry::elbow_radius_m},
    {"forearm", 2, kElbowOffset_m, 3, kElbowOffset_m, &ArmGeometry::forearm_radius_m},
    {"wrist 1", 3, kElbowOffset_m, 4, 0.0, &ArmGeometry::wrist_radius_m},
    {"wrist 2", 4, 0.0, 5, 0.0, &ArmGeometry::wrist_radius_m},
    {"wrist 3", 5, 0.0, 6, 0.0, &ArmGeometry::wrist_radius_m},
}};
// Farther than any point of the arm and the gripper can be from any joint axis (the chain's
// lengths added up, with the tool): bounds the sag of a joint-space step below its chord.
constexpr double kReach_m = 1.7;

// One checked configuration: each link's axis ends and the tool frame (z up), in W.
struct Pose {
  drivers::JointVector q_rad;
  std::array<std::array<Eigen::Vector3d, 2>, kLinks.size()> axis_W;
  Eigen::Isometry3d X_WT;
  int segment = 0;
  double opening_m = 0.0;
};

// How far a point can stray from the straight line between its places at a and b, the joints
// moving linearly between them (its path's curvature, at most the joints' turn squared times the
// reach, over the step).
double Sag_m(const Pose& a, const Pose& b) {
  const double turn_rad = (b.q_rad - a.q_rad).cwiseAbs().sum();
  return turn_rad * turn_rad * kReach_m / 8.0;
}

class ArmSweep {
 public:
  ArmSweep(const models::PlanarWorld& world, const SafetyConfig& config, const drivers::Ur5eKinematics& kinematics,
           const Eigen::Isometry3d& X_WB)
      : scene_(world), config_(config), kinematics_(kinematics), X_WB_(X_WB) {}

  SafetyVerdict Path(const ArmPath& path) const;

 private:
  Pose At(const drivers::JointVector& q_rad, const ArmPath::Sample& sample) const;
  SafetyVerdict Interval(const Pose& a, const Pose& b, const ArmPath& path) const;
  SafetyVerdict Links(const Pose& a, const Pose& b, const std::string& segment) const;
  SafetyVerdict Gripper(const Pose& a, const Pose& b, bool touch_nothing, const std::string& segment) const;
  // Whether b is close enough to a to be checked in one interval.
  bool Near(const drivers::JointVector& q_a, const Eigen::Vector3d& p_a, const drivers::JointVector& q_b,
            const Eigen::Vector3d& p_b) const {
    return (p_b - p_a).norm() <= config_.step_m && (q_b - q_a).cwiseAbs().maxCoeff() <= config_.step_rad;
  }

  Scene scene_;
  const SafetyConfig& config_;
  const drivers::Ur5eKinematics& kinematics_;
  Eigen::Isometry3d X_WB_;
};

Pose ArmSweep::At(const drivers::JointVector& q_rad, const ArmPath::Sample& sample) const {
  std::array<Eigen::Isometry3d, 7> X_WF;  // the DH frames 0 (base) to 6 (flange)
  X_WF[0] = X_WB_;
  const std::array<Eigen::Isometry3d, 6> X_BF = kinematics_.Frames(q_rad);
  for (std::size_t i = 0; i < X_BF.size(); ++i) X_WF[i + 1] = X_WB_ * X_BF[i];
  Pose pose;
  pose.q_rad = q_rad;
  pose.segment = sample.segment;
  pose.opening_m = sample.opening_m;
  auto on_axis = [&](int frame, double offset_m) -> Eigen::Vector3d {
    const Eigen::Isometry3d& X = X_WF[static_cast<std::size_t>(frame)];
    return X.translation() + offset_m * X.linear().col(2);
  };
  for (std::size_t k = 0; k < kLinks.size(); ++k) {
    pose.axis_W[k] = {on_axis(kLinks[k].start_frame, kLinks[k].start_offset_m),
                      on_axis(kLinks[k].end_frame, kLinks[k].end_offset_m)};
  }
  // The tool frame points down; the gripper's parts are placed with z up.
  pose.X_WT = X_WF[6] * Eigen::Translation3d(0.0, 0.0, kinematics_.tool_length_m()) *
              Eigen::AngleAxisd(models::kPi, Eigen::Vector3d::UnitX());
  return pose;
}

// Walks the set points: checks each one where the next would be too far from the last checked,
// the last of each segment, and splits a single step that is too long into equal parts.
SafetyVerdict ArmSweep::Path(const ArmPath& path) const {
  const std::vector<ArmPath::Sample>& s = path.samples;
  if (s.empty()) return {};
  std::vector<Eigen::Vector3d> p_tool(s.size());
  for (std::size_t k = 0; k < s.size(); ++k) p_tool[k] = kinematics_.Forward(s[k].q_rad).translation();
  Pose last = At(s[0].q_rad, s[0]);
  Eigen::Vector3d p_last = p_tool[0];
  for (std::size_t k = 1; k < s.size(); ++k) {
    const bool segment_ends = k + 1 == s.size() || s[k + 1].segment != s[k].segment;
    if (!segment_ends && Near(last.q_rad, p_last, s[k + 1].q_rad, p_tool[k + 1])) continue;
    const double travel = (p_tool[k] - p_last).norm() / config_.step_m;
    const double turn = (s[k].q_rad - last.q_rad).cwiseAbs().maxCoeff() / config_.step_rad;
    const int pieces = std::max(1, static_cast<int>(std::ceil(std::max(travel, turn))));
    const drivers::JointVector q_from = last.q_rad;
    for (int i = 1; i <= pieces; ++i) {
      const double f = static_cast<double>(i) / pieces;
      const Pose next = At(q_from + f * (s[k].q_rad - q_from), s[k]);
      if (SafetyVerdict v = Interval(last, next, path); !v.safe) return v;
      last = next;
    }
    p_last = p_tool[k];
  }
  return {};
}

SafetyVerdict ArmSweep::Interval(const Pose& a, const Pose& b, const ArmPath& path) const {
  const ArmPath::Segment& segment = path.segments[static_cast<std::size_t>(b.segment)];
  if (SafetyVerdict v = Links(a, b, segment.name); !v.safe) return v;
  return Gripper(a, b, segment.gripper_free, segment.name);
}

// Each link's capsule at b, grown by the most any point of it moves from a (its ends' moves,
// plus the sag of the joint-space step below its chord), against the table and every object.
SafetyVerdict ArmSweep::Links(const Pose& a, const Pose& b, const std::string& segment) const {
  const double sag_m = Sag_m(a, b);
  for (std::size_t k = 0; k < kLinks.size(); ++k) {
    const Eigen::Vector3d& p0 = b.axis_W[k][0];
    const Eigen::Vector3d& p1 = b.axis_W[k][1];
    const double moved_m = std::max((p0 - a.axis_W[k][0]).norm(), (p1 - a.axis_W[k][1]).norm());
    const double r = config_.arm.*kLinks[k].radius_m + moved_m + sag_m;
    if (std::min(p0.z(), p1.z()) - r < config_.arm.table_clearance_m)
      return Refusal(scene_.world(), segment, kLinks[k].name, -1);
    const Eigen::Vector3d axis = p1 - p0;
    const fcl::Capsuled capsule(r, axis.norm());
    Transform X = Transform::Identity();
    X.linear() = Eigen::Quaterniond::FromTwoVectors(Eigen::Vector3d::UnitZ(), axis).toRotationMatrix();
    X.translation() = 0.5 * (p0 + p1);
    const Eigen::AlignedBox3d bounds(p0.cwiseMin(p1) - Eigen::Vector3d::Constant(r),
                                     p0.cwiseMax(p1) + Eigen::Vector3d::Constant(r));
    const int hit = scene_.Hit(capsule, X, bounds, kNothing);
    if (hit >= 0) return Refusal(scene_.world(), segment, kLinks[k].name, hit);
  }
  return {};
}

// The gripper's parts above the pads stay off the table everywhere; where the segment says so,
// every part touches no object either.
SafetyVerdict ArmSweep::Gripper(const Pose& a, const Pose& b, bool touch_nothing, const std::string& segment) const {
  const double sag_m = Sag_m(a, b);
  for (const Part& part : GripperParts(config_.gripper, b.opening_m, false)) {
    const PlacedBox box = SweptBox(part, a.X_WT, b.X_WT, sag_m);
    const bool pads = std::string_view(part.name) == "pads";
    if (!pads && box.Bounds().min().z() < config_.arm.table_clearance_m)
      return Refusal(scene_.world(), segment, part.name, -1);
    if (!touch_nothing) continue;
    if (const int hit = scene_.Hit(box, kNothing); hit >= 0) return Refusal(scene_.world(), segment, part.name, hit);
  }
  return {};
}

}  // namespace

std::string SafetyVerdict::Describe() const {
  if (safe) return "safe";
  char line[160];
  if (object < 0) {
    std::snprintf(line, sizeof line, "%s: the %s would hit the table", segment.c_str(), part.c_str());
  } else {
    std::snprintf(line, sizeof line, "%s: the %s would hit object %d (%.3f m tall)", segment.c_str(), part.c_str(),
                  object, object_height_m);
  }
  return line;
}

SafetyVerdict SafetyChecker::CheckPush(const models::PlanarWorld& world, const models::Push& push, double safe_height_m,
                                       const models::PlanarState* predicted) const {
  const Sweep sweep(world, config_);
  const Eigen::Vector2d s = push.start_W, e = push.start_W + push.length_m * push.Direction();
  const Eigen::Vector3d top(s.x(), s.y(), safe_height_m), low(s.x(), s.y(), push.height_m);
  const Eigen::Vector3d end(e.x(), e.y(), push.height_m), lifted(e.x(), e.y(), safe_height_m);
  // Pushed: moved at all by the model (or, without a prediction, anything the pads meet).
  auto pushed = [&](int i) {
    if (predicted == nullptr) return true;
    const models::Pose2 &a = world.state.pose(i), &b = predicted->pose(i);
    return a.x_m != b.x_m || a.y_m != b.y_m || a.yaw_rad != b.yaw_rad;
  };
  auto pads_push = [&](const char* part, int i) { return std::string_view(part) == "pads" && pushed(i); };
  if (SafetyVerdict v = sweep.Line("push descent", top, low, push.direction_rad, 0.0, false, kTouchNothing); !v.safe)
    return v;
  if (SafetyVerdict v = sweep.Line("push line", low, end, push.direction_rad, 0.0, false, pads_push); !v.safe) return v;
  // The lift starts where the pushed objects now are (predicted, when known); the pads leave
  // what they pushed, the parts above them touch nothing.
  if (predicted == nullptr) return sweep.Line("push lift", end, lifted, push.direction_rad, 0.0, false, pads_push);
  const models::PlanarWorld after{world.scene, *predicted};
  return Sweep(after, config_).Line("push lift", end, lifted, push.direction_rad, 0.0, false, pads_push);
}

SafetyVerdict SafetyChecker::CheckGrasp(const models::PlanarWorld& world, const models::Grasp& grasp,
                                        double safe_height_m, double grasp_height_m) const {
  const Sweep sweep(world, config_);
  const Eigen::Vector3d top(grasp.pose_W.x_m, grasp.pose_W.y_m, safe_height_m);
  const Eigen::Vector3d low(grasp.pose_W.x_m, grasp.pose_W.y_m, grasp_height_m);
  return sweep.Line("grasp descent", top, low, grasp.pose_W.yaw_rad, grasp.opening_m, false, kTouchNothing);
}

SafetyVerdict SafetyChecker::CheckArm(const models::PlanarWorld& world, const drivers::Ur5eKinematics& kinematics,
                                      const Eigen::Isometry3d& X_WB, const ArmPath& path) const {
  return ArmSweep(world, config_, kinematics, X_WB).Path(path);
}

}  // namespace foresight::rt
