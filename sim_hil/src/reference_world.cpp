#include "foresight/sim_hil/reference_world.hpp"

#include "foresight/models/random.hpp"
#include "foresight/models/shapes.hpp"

#include <btBulletDynamicsCommon.h>

#include <algorithm>
#include <cmath>
#include <sstream>
#include <stdexcept>

namespace foresight::sim_hil {
namespace {

using models::Vec2;

const double kPadHalfThickness_m = kFingerPadHalfExtents_m.x();
const double kPadHalfWidth_m = kFingerPadHalfExtents_m.y();
const double kPadHalfHeight_m = kFingerPadHalfExtents_m.z();
constexpr double kPadMass_kg = 0.05;
constexpr double kMaxOpening_m = kGripperMaxOpening_m;
// Above every object: the descent check sweeps the pads from here down.
constexpr double kClearanceHeight_m = 0.3;
constexpr double kHullMargin_m = 0.001;
constexpr double kMovedDistance_m = 0.002;
constexpr double kMovedAngle_rad = 2.0 * models::kPi / 180.0;
constexpr double kTippedAngle_rad = 20.0 * models::kPi / 180.0;

btVector3 ToBt(const Eigen::Vector3d& v) { return {v.x(), v.y(), v.z()}; }
Eigen::Vector3d FromBt(const btVector3& v) { return {v.x(), v.y(), v.z()}; }
Eigen::Quaterniond FromBt(const btQuaternion& q) { return {q.w(), q.x(), q.y(), q.z()}; }

btTransform PlanarTransform(const Vec2& p, double z, double yaw) {
  btTransform t;
  t.setIdentity();
  t.setOrigin(btVector3(p.x(), p.y(), z));
  t.setRotation(btQuaternion(btVector3(0, 0, 1), yaw));
  return t;
}

double AngleBetween(const Eigen::Quaterniond& a, const Eigen::Quaterniond& b) { return a.angularDistance(b); }

// Collects objects (user index >= 0) penetrating a probe body.
struct OverlapCallback : btCollisionWorld::ContactResultCallback {
  explicit OverlapCallback(const btCollisionObject* probe) : probe_(probe) {}
  btScalar addSingleResult(btManifoldPoint& cp, const btCollisionObjectWrapper* a, int, int,
                           const btCollisionObjectWrapper* b, int, int) override {
    const btCollisionObject* other =
        a->getCollisionObject() == probe_ ? b->getCollisionObject() : a->getCollisionObject();
    if (other->getUserIndex() >= 0 && cp.getDistance() < -1e-4 &&
        std::find(hits.begin(), hits.end(), other->getUserIndex()) == hits.end()) {
      hits.push_back(other->getUserIndex());
    }
    return 0;
  }
  const btCollisionObject* probe_;
  std::vector<int> hits;
};

}  // namespace

Eigen::Quaterniond QuaternionFromRpy(const Eigen::Vector3d& rpy_rad) {
  return Eigen::AngleAxisd(rpy_rad.z(), Eigen::Vector3d::UnitZ()) *
         Eigen::AngleAxisd(rpy_rad.y(), Eigen::Vector3d::UnitY()) *
         Eigen::AngleAxisd(rpy_rad.x(), Eigen::Vector3d::UnitX());
}

struct ReferenceWorld::Impl {
  Impl(const WorldConfig& c, const Scenario& s) : config(c), scenario(s) {}
  ~Impl() {
    RemovePadRig(&arm);  // the arm gripper, if attached (its kinematic wrist owns a motion state)
    DestroyWorld();
  }

  const WorldConfig& config;
  const Scenario& scenario;
  btDefaultCollisionConfiguration collision_config;
  std::unique_ptr<btCollisionDispatcher> dispatcher;
  std::unique_ptr<btDbvtBroadphase> broadphase;
  std::unique_ptr<btSequentialImpulseConstraintSolver> solver;
  std::unique_ptr<btDiscreteDynamicsWorld> world;

  // Shapes live as long as the world object; bodies are rebuilt.
  std::vector<std::unique_ptr<btCollisionShape>> shape_storage;
  std::vector<btCollisionShape*> object_shape;  // per object
  btStaticPlaneShape table_shape{btVector3(0, 0, 1), 0};
  btBoxShape pusher_shape{btVector3(2 * kPadHalfThickness_m, kPadHalfWidth_m, kPadHalfHeight_m)};
  btBoxShape pad_shape{btVector3(kPadHalfThickness_m, kPadHalfWidth_m, kPadHalfHeight_m)};
  btBoxShape wrist_shape{btVector3(0.01, 0.01, 0.01)};

  std::unique_ptr<btRigidBody> table;
  std::vector<std::unique_ptr<btRigidBody>> bodies;  // null while not in the world
  std::vector<std::uint8_t> removed;
  double time_s = 0.0;

  // A prism hull whose surface, Bullet's own hull margin included, lies `margin` outside the true
  // outline: its points are the outline moved inward by the hull margin less `margin`.
  static std::unique_ptr<btCollisionShape> MakeHull(const models::ConvexPolygon& polygon, double half_h,
                                                    double margin) {
    auto hull = std::make_unique<btConvexHullShape>();
    const double inset = kHullMargin_m - margin;
    const models::ConvexPolygon inner = polygon.Offset(-inset);
    for (const Vec2& v : inner.vertices()) {
      hull->addPoint(btVector3(v.x(), v.y(), -half_h + inset), false);
      hull->addPoint(btVector3(v.x(), v.y(), half_h - inset), false);
    }
    hull->recalcLocalAabb();
    hull->setMargin(kHullMargin_m);
    return hull;
  }

  // The body's collision shape, grown by the configured collision margin on every side.
  btCollisionShape* MakeShape(const models::ShapeDef& def) {
    auto keep = [this](std::unique_ptr<btCollisionShape> s) {
      shape_storage.push_back(std::move(s));
      return shape_storage.back().get();
    };
    const double m = config.collision_margin_m;
    const double half_h = 0.5 * def.height_m;
    switch (def.primitive) {
      case models::PrimitiveKind::kBox:
        return keep(std::make_unique<btBoxShape>(btVector3(def.box.half_x_m + m, def.box.half_y_m + m, half_h + m)));
      case models::PrimitiveKind::kCylinder:
        return keep(std::make_unique<btCylinderShapeZ>(
            btVector3(def.cylinder_radius_m + m, def.cylinder_radius_m + m, half_h + m)));
      case models::PrimitiveKind::kConvexPrism:
        return keep(MakeHull(def.cross_section_B.part(0), half_h, m));
      case models::PrimitiveKind::kCompoundOfPrisms: {
        auto compound = std::make_unique<btCompoundShape>();
        btTransform identity;
        identity.setIdentity();
        for (const models::ConvexPolygon& part : def.cross_section_B.parts()) {
          compound->addChildShape(identity, keep(MakeHull(part, half_h, m)));
        }
        return keep(std::move(compound));
      }
    }
    return nullptr;
  }

  void CreateWorld() {
    dispatcher = std::make_unique<btCollisionDispatcher>(&collision_config);
    broadphase = std::make_unique<btDbvtBroadphase>();
    solver = std::make_unique<btSequentialImpulseConstraintSolver>();
    world =
        std::make_unique<btDiscreteDynamicsWorld>(dispatcher.get(), broadphase.get(), solver.get(), &collision_config);
    world->setGravity(btVector3(0, 0, -config.gravity_mps2));
    world->getSolverInfo().m_numIterations = config.solver_iterations;
    btRigidBody::btRigidBodyConstructionInfo info(0.0, nullptr, &table_shape);
    // Bullet combines rolling and spinning friction as a_spin * b_lateral + b_spin * a_lateral:
    // the table's own are zero, so a block's 0.001 gives 0.001 * 1.1 against the table.
    info.m_friction = config.table_friction;
    info.m_rollingFriction = 0.0;
    info.m_spinningFriction = 0.0;
    table = std::make_unique<btRigidBody>(info);
    table->setUserIndex(-1);
    world->addRigidBody(table.get());
  }

  void DestroyWorld() {
    if (!world) return;
    for (int i = world->getNumConstraints() - 1; i >= 0; --i) world->removeConstraint(world->getConstraint(i));
    for (int i = world->getNumCollisionObjects() - 1; i >= 0; --i) {
      world->removeCollisionObject(world->getCollisionObjectArray()[i]);
    }
    for (auto& b : bodies) b.reset();
    table.reset();
    world.reset();
    solver.reset();
    broadphase.reset();
    dispatcher.reset();
  }

  void AddObject(int i, const BodyState& s) {
    const models::ShapeDef& def = models::GetShape(scenario.objects[static_cast<std::size_t>(i)].shape);
    btCollisionShape* shape = object_shape[static_cast<std::size_t>(i)];
    btVector3 inertia(0, 0, 0);
    const double mass = def.mass_kg * config.block_mass_scale;
    shape->calculateLocalInertia(mass, inertia);
    btRigidBody::btRigidBodyConstructionInfo info(mass, nullptr, shape, inertia);
    info.m_friction = def.lateral_friction * config.block_friction_scale;
    info.m_rollingFriction = def.rolling_friction;
    info.m_spinningFriction = def.spinning_friction;
    info.m_startWorldTransform.setOrigin(ToBt(s.p_W));
    info.m_startWorldTransform.setBasis(btMatrix3x3(s.R_WB(0, 0), s.R_WB(0, 1), s.R_WB(0, 2), s.R_WB(1, 0),
                                                    s.R_WB(1, 1), s.R_WB(1, 2), s.R_WB(2, 0), s.R_WB(2, 1),
                                                    s.R_WB(2, 2)));
    auto body = std::make_unique<btRigidBody>(info);
    body->setLinearVelocity(ToBt(s.v_W));
    body->setAngularVelocity(ToBt(s.w_W));
    body->setActivationState(DISABLE_DEACTIVATION);
    body->setUserIndex(i);
    world->addRigidBody(body.get());
    bodies[static_cast<std::size_t>(i)] = std::move(body);
  }

  BodyState StateOf(int i, const std::vector<BodyState>& fallback) const {
    const btRigidBody* b = bodies[static_cast<std::size_t>(i)].get();
    if (!b) return fallback[static_cast<std::size_t>(i)];
    const btTransform& t = b->getWorldTransform();
    BodyState s;
    s.p_W = FromBt(t.getOrigin());
    for (int r = 0; r < 3; ++r) {
      for (int c = 0; c < 3; ++c) s.R_WB(r, c) = t.getBasis()[r][c];
    }
    s.v_W = FromBt(b->getLinearVelocity());
    s.w_W = FromBt(b->getAngularVelocity());
    return s;
  }

  void Rebuild(const WorldState& state) {
    RemovePadRig(&arm);
    DestroyWorld();
    CreateWorld();
    removed = state.removed;
    last_state = state.objects;
    for (int i = 0; i < static_cast<int>(state.objects.size()); ++i) {
      if (!removed[static_cast<std::size_t>(i)]) AddObject(i, state.objects[static_cast<std::size_t>(i)]);
    }
    time_s = state.time_s;
  }

  WorldState Save() const {
    WorldState s;
    s.objects.resize(bodies.size());
    for (int i = 0; i < static_cast<int>(bodies.size()); ++i)
      s.objects[static_cast<std::size_t>(i)] = StateOf(i, last_state);
    s.removed = removed;
    s.time_s = time_s;
    return s;
  }

  void Step() {
    world->stepSimulation(config.time_step_s, 0, config.time_step_s);
    time_s += config.time_step_s;
  }

  bool AtRest() const {
    for (const auto& b : bodies) {
      if (!b) continue;
      if (b->getLinearVelocity().length() >= config.settle_speed_mps ||
          b->getAngularVelocity().length() >= config.settle_angular_speed_radps) {
        return false;
      }
    }
    return true;
  }

  double Settle() {
    constexpr int kMinSteps = 12;
    const int max_steps = static_cast<int>(std::ceil(config.settle_max_s / config.time_step_s));
    int n = 0;
    for (; n < max_steps; ++n) {
      if (n >= kMinSteps && AtRest()) break;
      Step();
    }
    return n * config.time_step_s;
  }

  std::unique_ptr<btRigidBody> MakeKinematic(btCollisionShape* shape, const btTransform& t) {
    btRigidBody::btRigidBodyConstructionInfo info(0.0, new btDefaultMotionState(t), shape);
    info.m_friction = config.finger_friction;
    auto body = std::make_unique<btRigidBody>(info);
    body->setCollisionFlags(body->getCollisionFlags() | btCollisionObject::CF_KINEMATIC_OBJECT);
    body->setActivationState(DISABLE_DEACTIVATION);
    body->setUserIndex(-2);
    return body;
  }

  static void MoveKinematic(btRigidBody* body, const btTransform& t) { body->getMotionState()->setWorldTransform(t); }

  static void DeleteKinematic(std::unique_ptr<btRigidBody>& body) {
    delete body->getMotionState();
    body.reset();
  }

  // Objects penetrating a box of half extents `half` posed at `t` (one probe per box).
  std::vector<int> Overlaps(const btVector3& half, const btTransform& t) {
    btBoxShape probe_shape(half);
    btCollisionObject probe;
    probe.setCollisionShape(&probe_shape);
    probe.setWorldTransform(t);
    OverlapCallback cb(&probe);
    world->contactTest(&probe, cb);
    return cb.hits;
  }

  // A kinematic wrist (no contacts) with two dynamic pads on sliders along its x axis, the pads
  // `pad_offset` from the wrist's centre at X_pads; each slider's motor moves its pad under a force
  // limit.
  struct PadRig {
    std::unique_ptr<btRigidBody> wrist;
    std::array<std::unique_ptr<btRigidBody>, 2> pads;
    std::array<std::unique_ptr<btSliderConstraint>, 2> sliders;
    double pad_offset = 0.0;
  };

  void AddPadRig(const btTransform& X_wrist, const std::array<btTransform, 2>& X_pads, double pad_offset, PadRig* rig) {
    rig->pad_offset = pad_offset;
    rig->wrist = MakeKinematic(&wrist_shape, X_wrist);
    world->addRigidBody(rig->wrist.get(), btBroadphaseProxy::DefaultFilter, 0);
    for (int i = 0; i < 2; ++i) {
      btVector3 inertia;
      pad_shape.calculateLocalInertia(kPadMass_kg, inertia);
      btRigidBody::btRigidBodyConstructionInfo info(kPadMass_kg, nullptr, &pad_shape, inertia);
      info.m_friction = config.finger_friction;
      info.m_startWorldTransform = X_pads[static_cast<std::size_t>(i)];
      auto& pad = rig->pads[static_cast<std::size_t>(i)];
      pad = std::make_unique<btRigidBody>(info);
      pad->setFlags(pad->getFlags() | BT_DISABLE_WORLD_GRAVITY);
      pad->setActivationState(DISABLE_DEACTIVATION);
      pad->setUserIndex(-3 - i);
      world->addRigidBody(pad.get());
      pad->setGravity(btVector3(0, 0, 0));
      btTransform frame_in_wrist;
      frame_in_wrist.setIdentity();
      frame_in_wrist.setRotation(btQuaternion(btVector3(0, 0, 1), i == 0 ? 0.0 : models::kPi));
      btTransform frame_in_pad;
      frame_in_pad.setIdentity();
      frame_in_pad.setOrigin(btVector3(-pad_offset, 0, 0));
      auto& slider = rig->sliders[static_cast<std::size_t>(i)];
      slider = std::make_unique<btSliderConstraint>(*rig->wrist, *pad, frame_in_wrist, frame_in_pad, true);
      slider->setLowerLinLimit(kPadHalfThickness_m - pad_offset);
      slider->setUpperLinLimit(0.0);
      slider->setLowerAngLimit(0.0);
      slider->setUpperAngLimit(0.0);
      slider->setPoweredLinMotor(true);
      world->addConstraint(slider.get(), true);
    }
  }

  void RemovePadRig(PadRig* rig) {
    if (!rig->wrist) return;
    for (auto& s : rig->sliders) world->removeConstraint(s.get());
    for (auto& p : rig->pads) world->removeRigidBody(p.get());
    world->removeRigidBody(rig->wrist.get());
    DeleteKinematic(rig->wrist);
    for (auto& s : rig->sliders) s.reset();
    for (auto& p : rig->pads) p.reset();
  }

  // The gap between the pads' inner faces (the pads level with each other).
  static double Opening(const PadRig& rig) {
    const btVector3 d = rig.pads[0]->getWorldTransform().getOrigin() - rig.pads[1]->getWorldTransform().getOrigin();
    return std::sqrt(d.x() * d.x() + d.y() * d.y()) - 2 * kPadHalfThickness_m;
  }

  // Whether `object` touches each pad.
  void PadContacts(int object, bool* left, bool* right) const {
    *left = *right = false;
    btDispatcher* contacts = world->getDispatcher();
    for (int m = 0; m < contacts->getNumManifolds(); ++m) {
      const btPersistentManifold* manifold = contacts->getManifoldByIndexInternal(m);
      const int a = manifold->getBody0()->getUserIndex(), b = manifold->getBody1()->getUserIndex();
      const int other = a == object ? b : (b == object ? a : 0);
      bool touching = false;
      for (int c = 0; c < manifold->getNumContacts(); ++c)
        touching |= manifold->getContactPoint(c).getDistance() < 1e-3;
      if (touching && other == -3) *left = true;
      if (touching && other == -4) *right = true;
    }
  }

  PadRig arm;  // the controller-driven gripper while attached

  std::vector<BodyState> last_state;  // poses of objects not in the Bullet world
};

ReferenceWorld::ReferenceWorld(const Scenario& scenario, const WorldConfig& config,
                               const std::optional<Perturbation>& perturbation)
    : scenario_(scenario), config_(config), impl_(std::make_unique<Impl>(config_, scenario_)) {
  if (!(config_.collision_margin_m >= 0.0 && config_.collision_margin_m <= kMaxCollisionMargin_m)) {
    std::ostringstream s;
    s << "reference world: collision margin must be in [0, " << kMaxCollisionMargin_m * 1000.0 << "] mm (got "
      << config_.collision_margin_m * 1000.0 << " mm)";
    throw std::invalid_argument(s.str());
  }
  Impl& w = *impl_;
  const std::size_t n = scenario_.objects.size();
  for (const SceneObject& o : scenario_.objects) w.object_shape.push_back(w.MakeShape(models::GetShape(o.shape)));
  w.bodies.resize(n);
  w.removed.assign(n, 0);
  w.last_state.resize(n);
  w.CreateWorld();
  // Place objects one at a time, each settled before the next (the published procedure).
  models::RandomStream rng(models::HashKeys(perturbation ? perturbation->seed : 0, 0x5eed));
  for (std::size_t i = 0; i < n; ++i) {
    const SceneObject& o = scenario_.objects[i];
    BodyState s;
    s.p_W = o.p_W;
    s.R_WB = QuaternionFromRpy(o.rpy_rad).toRotationMatrix();
    if (perturbation) {
      s.p_W.x() += perturbation->position_sigma_m * rng.Normal();
      s.p_W.y() += perturbation->position_sigma_m * rng.Normal();
      s.R_WB = Eigen::AngleAxisd(perturbation->yaw_sigma_rad * rng.Normal(), Eigen::Vector3d::UnitZ()) * s.R_WB;
    }
    w.last_state[i] = s;
    w.AddObject(static_cast<int>(i), s);
    w.Settle();
  }
}

ReferenceWorld::~ReferenceWorld() = default;

bool ReferenceWorld::removed(int object) const { return impl_->removed[static_cast<std::size_t>(object)] != 0; }

ObjectPose ReferenceWorld::Pose(int object) const {
  const BodyState s = impl_->StateOf(object, impl_->last_state);
  ObjectPose p;
  p.p_W = s.p_W;
  p.q_WB = Eigen::Quaterniond(s.R_WB);
  p.yaw_rad = models::SplitYaw(s.R_WB).yaw_rad;
  return p;
}

std::vector<ObjectPose> ReferenceWorld::Poses() const {
  std::vector<ObjectPose> out;
  out.reserve(static_cast<std::size_t>(num_objects()));
  for (int i = 0; i < num_objects(); ++i) out.push_back(Pose(i));
  return out;
}

WorldState ReferenceWorld::Save() const { return impl_->Save(); }

void ReferenceWorld::Restore(const WorldState& state) { impl_->Rebuild(state); }

void ReferenceWorld::PerturbPoses(const Perturbation& perturbation) {
  WorldState s = Save();
  models::RandomStream rng(models::HashKeys(perturbation.seed, 0x9e27));
  for (BodyState& b : s.objects) {
    b.p_W.x() += perturbation.position_sigma_m * rng.Normal();
    b.p_W.y() += perturbation.position_sigma_m * rng.Normal();
    b.R_WB = Eigen::AngleAxisd(perturbation.yaw_sigma_rad * rng.Normal(), Eigen::Vector3d::UnitZ()) * b.R_WB;
  }
  Restore(s);
}

double ReferenceWorld::Settle() { return impl_->Settle(); }

namespace {

// Fills the report's per-object lists by comparing poses before and after a primitive.
void Summarise(const std::vector<ObjectPose>& before, const std::vector<ObjectPose>& after, const ReferenceWorld& world,
               ActionReport* report) {
  for (int i = 0; i < static_cast<int>(after.size()); ++i) {
    const ObjectPose& a = before[static_cast<std::size_t>(i)];
    const ObjectPose& b = after[static_cast<std::size_t>(i)];
    if ((b.p_W - a.p_W).norm() > kMovedDistance_m || AngleBetween(a.q_WB, b.q_WB) > kMovedAngle_rad) {
      report->moved.push_back(i);
    }
    if (world.removed(i)) continue;
    if (!world.config().workspace.Contains(b.p_W.head<2>())) report->left_workspace.push_back(i);
    const Eigen::Vector3d up_a = a.q_WB * Eigen::Vector3d::UnitZ(), up_b = b.q_WB * Eigen::Vector3d::UnitZ();
    if (std::acos(std::clamp(up_a.dot(up_b), -1.0, 1.0)) > kTippedAngle_rad) report->tipped.push_back(i);
  }
  report->final_poses = after;
}

std::string Describe(const std::vector<int>& ids) {
  std::ostringstream s;
  for (std::size_t i = 0; i < ids.size(); ++i) s << (i ? ", " : "") << ids[i];
  return s.str();
}

bool Finite(std::initializer_list<double> values) {
  return std::all_of(values.begin(), values.end(), [](double v) { return std::isfinite(v); });
}

}  // namespace

std::vector<int> ReferenceWorld::PushDescentBlockers(const models::Push& command) const {
  const double bottom = command.height_m, top = kClearanceHeight_m;
  const btVector3 half(2 * kPadHalfThickness_m, kPadHalfWidth_m, 0.5 * (top - bottom));
  return impl_->Overlaps(half, PlanarTransform(command.start_W, 0.5 * (top + bottom), command.direction_rad));
}

ActionReport ReferenceWorld::Push(const models::Push& command) {
  ActionReport report;
  if (!Finite({command.start_W.x(), command.start_W.y(), command.direction_rad, command.length_m, command.height_m}) ||
      command.length_m <= 0.0 || command.length_m > config_.max_push_length_m || command.height_m < 0.0 ||
      command.height_m > 0.1) {
    report.status = ActionStatus::kInvalid;
    std::ostringstream s;
    s << "push: length must be in (0, " << config_.max_push_length_m << "] m and height in [0, 0.1] m, all finite"
      << " (got length " << command.length_m << ", height " << command.height_m << ")";
    report.message = s.str();
    report.final_poses = Poses();
    return report;
  }
  Impl& w = *impl_;
  Restore(Save());
  const std::vector<ObjectPose> before = Poses();
  report.blocking = PushDescentBlockers(command);
  if (!report.blocking.empty()) {
    report.status = ActionStatus::kBlockedOnDescent;
    report.message = "push: the closed gripper would land on object(s) " + Describe(report.blocking);
    report.final_poses = before;
    return report;
  }
  const double t0 = w.time_s;
  // Closed pads as one kinematic box, 12.7 mm along the push and 22 mm across it.
  const double z = command.height_m + kPadHalfHeight_m;
  const Vec2 dir(std::cos(command.direction_rad), std::sin(command.direction_rad));
  std::unique_ptr<btRigidBody> pusher =
      w.MakeKinematic(&w.pusher_shape, PlanarTransform(command.start_W, z, command.direction_rad));
  w.world->addRigidBody(pusher.get());
  const int steps =
      std::max(1, static_cast<int>(std::ceil(command.length_m / (config_.push_speed_mps * config_.time_step_s))));
  for (int k = 1; k <= steps; ++k) {
    const Vec2 p = command.start_W + dir * (command.length_m * k / steps);
    Impl::MoveKinematic(pusher.get(), PlanarTransform(p, z, command.direction_rad));
    w.Step();
  }
  // Retreat: the gripper leaves upwards; the scene then settles.
  w.world->removeRigidBody(pusher.get());
  Impl::DeleteKinematic(pusher);
  w.Settle();
  report.sim_time_s = w.time_s - t0;
  Summarise(before, Poses(), *this, &report);
  return report;
}

GraspReport ReferenceWorld::Grasp(const GraspCommand& command) {
  GraspReport report;
  if (!Finite({command.center_W.x(), command.center_W.y(), command.yaw_rad, command.opening_m}) ||
      command.opening_m <= 0.0 || command.opening_m > kMaxOpening_m + 1e-9) {
    report.status = ActionStatus::kInvalid;
    std::ostringstream s;
    s << "grasp: opening must be in (0, " << kMaxOpening_m << "] m and centre and yaw finite (got opening "
      << command.opening_m << ")";
    report.message = s.str();
    report.final_poses = Poses();
    return report;
  }
  Impl& w = *impl_;
  Restore(Save());
  const std::vector<ObjectPose> before = Poses();
  const double t0 = w.time_s;
  const Vec2 axis(std::cos(command.yaw_rad), std::sin(command.yaw_rad));
  const double pad_offset = 0.5 * command.opening_m + kPadHalfThickness_m;
  const double z = config_.grasp_height_m + kPadHalfHeight_m;

  // Descent check: both open pads swept from above every object down to the grasp height.
  const double top = kClearanceHeight_m, bottom = config_.grasp_height_m;
  const btVector3 probe_half(kPadHalfThickness_m, kPadHalfWidth_m, 0.5 * (top - bottom));
  for (double side : {1.0, -1.0}) {
    for (int id : w.Overlaps(probe_half, PlanarTransform(command.center_W + side * pad_offset * axis,
                                                         0.5 * (top + bottom), command.yaw_rad))) {
      if (std::find(report.blocking.begin(), report.blocking.end(), id) == report.blocking.end()) {
        report.blocking.push_back(id);
      }
    }
  }
  if (!report.blocking.empty()) {
    report.status = ActionStatus::kBlockedOnDescent;
    report.message = "grasp: an open finger would land on object(s) " + Describe(report.blocking);
    report.final_poses = before;
    return report;
  }

  // Kinematic wrist (no contacts) carrying two dynamic pads on sliders along the closing axis;
  // each slider's motor closes its pad under a force limit.
  Impl::PadRig rig;
  w.AddPadRig(PlanarTransform(command.center_W, z, command.yaw_rad),
              {PlanarTransform(command.center_W + pad_offset * axis, z, command.yaw_rad),
               PlanarTransform(command.center_W - pad_offset * axis, z, command.yaw_rad + models::kPi)},
              pad_offset, &rig);
  for (auto& slider : rig.sliders) {
    slider->setMaxLinMotorForce(config_.grasp_force_n);
    slider->setTargetLinMotorVelocity(-config_.grasp_close_speed_mps);
  }
  std::unique_ptr<btRigidBody>& wrist = rig.wrist;
  std::array<std::unique_ptr<btRigidBody>, 2>& pads = rig.pads;
  std::array<std::unique_ptr<btSliderConstraint>, 2>& sliders = rig.sliders;
  auto opening = [&]() { return Impl::Opening(rig); };

  // Close until both pads stop (or the stroke is used up).
  const int max_close_steps =
      static_cast<int>(std::ceil((kMaxOpening_m / (2 * config_.grasp_close_speed_mps) + 0.5) / config_.time_step_s));
  int still = 0;
  for (int k = 0; k < max_close_steps && still < 24; ++k) {
    w.Step();
    const bool moving = pads[0]->getLinearVelocity().length() > 1e-3 || pads[1]->getLinearVelocity().length() > 1e-3;
    still = (k > 24 && !moving) ? still + 1 : 0;
  }
  report.opening_m = opening();

  // Lift at constant speed with the motors still squeezing.
  const int lift_steps =
      static_cast<int>(std::ceil(config_.lift_height_m / (config_.lift_speed_mps * config_.time_step_s)));
  for (int k = 1; k <= lift_steps; ++k) {
    Impl::MoveKinematic(wrist.get(),
                        PlanarTransform(command.center_W, z + config_.lift_height_m * k / lift_steps, command.yaw_rad));
    w.Step();
  }
  for (int k = 0; k < 48; ++k) w.Step();  // hold still so a slipping object shows

  // Judge by the target itself: raised, and touching both pads.
  const int target = target_index();
  const ObjectPose target_pose = Pose(target);
  report.target_lifted =
      target_pose.p_W.z() - before[static_cast<std::size_t>(target)].p_W.z() > 0.5 * config_.lift_height_m;
  w.PadContacts(target, &report.contact_left, &report.contact_right);
  report.success = report.target_lifted && report.contact_left && report.contact_right;
  report.lifted_poses = Poses();
  for (int i = 0; i < 2; ++i) {
    const btTransform& t = pads[static_cast<std::size_t>(i)]->getWorldTransform();
    report.lifted_pads[static_cast<std::size_t>(i)] = {FromBt(t.getOrigin()), FromBt(t.getRotation())};
  }

  // Retrieved: the target leaves the scene with the robot. Otherwise open, retreat and settle.
  if (report.success) {
    w.last_state[static_cast<std::size_t>(target)] = w.StateOf(target, w.last_state);
    w.world->removeRigidBody(w.bodies[static_cast<std::size_t>(target)].get());
    w.bodies[static_cast<std::size_t>(target)].reset();
    w.removed[static_cast<std::size_t>(target)] = 1;
  } else {
    for (auto& s : sliders) s->setTargetLinMotorVelocity(config_.grasp_close_speed_mps);
    for (int k = 0; k < 96; ++k) w.Step();
  }
  w.RemovePadRig(&rig);
  w.Settle();
  report.sim_time_s = w.time_s - t0;
  Summarise(before, Poses(), *this, &report);
  return report;
}

namespace {

// The wrist body's frame from the tool frame: at the pads' centre height, z up, x the closing axis.
btTransform WristFromTool(const Eigen::Isometry3d& X_WT) {
  const Eigen::Isometry3d X = X_WT * Eigen::Translation3d(0.0, 0.0, -kPadHalfHeight_m) *
                              Eigen::AngleAxisd(models::kPi, Eigen::Vector3d::UnitX());
  const Eigen::Quaterniond q(X.linear());
  btTransform t;
  t.setOrigin(ToBt(X.translation()));
  t.setRotation(btQuaternion(q.x(), q.y(), q.z(), q.w()));
  return t;
}

}  // namespace

void ReferenceWorld::AttachArmGripper(const ArmGripperCommand& start) {
  Impl& w = *impl_;
  Restore(Save());
  const btTransform X_wrist = WristFromTool(start.X_WT);
  const double offset = 0.5 * kMaxOpening_m + kPadHalfThickness_m;
  std::array<btTransform, 2> X_pads;
  for (int i = 0; i < 2; ++i) {
    X_pads[static_cast<std::size_t>(i)] = X_wrist;
    X_pads[static_cast<std::size_t>(i)].setOrigin(X_wrist * btVector3(i == 0 ? offset : -offset, 0, 0));
    X_pads[static_cast<std::size_t>(i)].setRotation(X_wrist.getRotation() *
                                                    btQuaternion(btVector3(0, 0, 1), i == 0 ? 0.0 : models::kPi));
  }
  w.AddPadRig(X_wrist, X_pads, offset, &w.arm);
  for (auto& s : w.arm.sliders) s->setMaxLinMotorForce(start.force_n);
}

ArmGripperState ReferenceWorld::StepArm(const ArmGripperCommand& command) {
  Impl& w = *impl_;
  ArmGripperState state;
  if (!w.arm.wrist) return state;
  Impl::MoveKinematic(w.arm.wrist.get(), WristFromTool(command.X_WT));
  // Each pad towards its share of the commanded gap, no faster than 0.2 m/s, under the force limit.
  constexpr double kMaxPadSpeed_mps = 0.2;
  const double opening = std::clamp(command.opening_m, 0.0, kMaxOpening_m);
  const double dt = config_.time_step_s;
  const double velocity =
      std::clamp((0.5 * (opening - Impl::Opening(w.arm))) / dt, -kMaxPadSpeed_mps, kMaxPadSpeed_mps);
  for (auto& s : w.arm.sliders) {
    s->setMaxLinMotorForce(command.force_n);
    s->setTargetLinMotorVelocity(velocity);
  }
  w.Step();
  state.opening_m = Impl::Opening(w.arm);
  w.PadContacts(target_index(), &state.target_left, &state.target_right);
  return state;
}

void ReferenceWorld::DetachArmGripper() { impl_->RemovePadRig(&impl_->arm); }

bool ReferenceWorld::arm_attached() const { return impl_->arm.wrist != nullptr; }

}  // namespace foresight::sim_hil
