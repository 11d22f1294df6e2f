#include "foresight/bench/sim_robot.hpp"

#include "foresight/models/random.hpp"
#include "foresight/sim_hil/ground_truth.hpp"
#include "foresight/sim_hil/scene_view.hpp"

#include <atomic>
#include <cmath>
#include <numeric>
#include <stdexcept>
#include <thread>

namespace foresight::bench {

// The base turned to face +x: nearer q1 = 0 the solution folds the elbow down onto the table,
// where the safety check refuses every move.
sim_hil::DriveEmulatorOptions HomeEmulatorOptions(const drivers::DeviceConfig& config,
                                                  const Eigen::Vector3d& home_B_m) {
  const drivers::Ur5eKinematics kinematics(config.arm.tool_length_m);
  drivers::JointVector q_ref, q;
  q_ref << models::kPi, -1.6, 1.6, -1.57, -1.57, 0.0;
  if (!kinematics.Inverse(drivers::Ur5eKinematics::TopDownPose(home_B_m, 0.0), q_ref, q)) {
    throw std::runtime_error("sim robot: the home pose is out of the arm's reach");
  }
  sim_hil::DriveEmulatorOptions o;
  for (int j = 0; j < drivers::kArmJoints; ++j) o.initial_joint_rad[static_cast<std::size_t>(j)] = q[j];
  o.initial_opening_mm = 1000.0 * sim_hil::kGripperMaxOpening_m;
  return o;
}

namespace {

void HashFrame(const drivers::CanFrame& f, std::uint64_t* h) {
  auto mix = [h](std::uint64_t byte) { *h = (*h ^ byte) * 1099511628211ull; };
  for (int k = 0; k < 4; ++k) mix((f.id >> (8 * k)) & 0xFF);
  mix(static_cast<std::uint64_t>(f.dlc) | (f.extended ? 0x10u : 0u) | (f.remote ? 0x20u : 0u) | (f.error ? 0x40u : 0u));
  for (int k = 0; k < f.dlc && k < 8; ++k) mix(f.data[static_cast<std::size_t>(k)]);
  for (int k = 0; k < 8; ++k) mix((static_cast<std::uint64_t>(f.timestamp_ns) >> (8 * k)) & 0xFF);
}

}  // namespace

// The streamed frames' renderer: the cycle thread posts a captured scene, a persistent worker
// thread renders it in row bands while physics runs on, and when the frame is due the cycle
// thread renders the bands still unclaimed and waits for those in flight. The frame is the same
// whichever thread draws which band (SceneRenderer::RasterBand, NoiseBand).
//
// Each frame is 2 x bands tasks, raster bands then noise bands, numbered on from the previous
// frame's: the posted frame's tasks are [end_ - tasks_, end_). A claim takes next_ only below the
// end its claimant read, so a worker late from one frame never takes the next one's tasks, and
// nothing is reset between frames. A noise band starts once done_ shows every raster band done.
// Post and Finish: cycle thread only, alternately.
class SimRobot::StreamRender {
 public:
  explicit StreamRender(const sim_hil::CameraConfig& camera)
      : renderer_(camera), tasks_(2 * renderer_.bands()), worker_([this] { Run(); }) {}
  ~StreamRender() {
    stop_.store(true, std::memory_order_relaxed);
    wake_.fetch_add(1, std::memory_order_release);
    wake_.notify_one();
    worker_.join();
  }
  StreamRender(const StreamRender&) = delete;
  StreamRender& operator=(const StreamRender&) = delete;

  // Starts rendering `bodies` with this noise seed; the previous frame must be finished.
  void Post(std::span<const sim_hil::RenderBody> bodies, std::uint64_t noise_seed) {
    renderer_.SetNoiseSeed(noise_seed);
    renderer_.BeginRgbd(bodies, &frame_);
    end_.store(end_.load(std::memory_order_relaxed) + tasks_, std::memory_order_release);
    wake_.fetch_add(1, std::memory_order_release);
    wake_.notify_one();
  }

  // The posted frame, complete; valid until the next Post.
  const sim_hil::RgbdFrame& Finish() {
    const std::int64_t end = end_.load(std::memory_order_relaxed);
    Work(end);
    while (done_.load(std::memory_order_acquire) < end) std::this_thread::yield();
    return frame_;
  }

 private:
  void Run() {
    std::uint32_t seen = 0;
    for (;;) {
      wake_.wait(seen, std::memory_order_acquire);
      seen = wake_.load(std::memory_order_acquire);
      if (stop_.load(std::memory_order_relaxed)) return;
      Work(end_.load(std::memory_order_acquire));
    }
  }

  // Claims and runs the frame's tasks below `end` until none is left.
  void Work(std::int64_t end) {
    const std::int64_t begin = end - tasks_, bands = tasks_ / 2;
    std::int64_t task = next_.load(std::memory_order_relaxed);
    while (task < end) {
      if (!next_.compare_exchange_weak(task, task + 1, std::memory_order_relaxed)) continue;
      const auto band = static_cast<int>(task - begin);
      if (band < bands) {
        renderer_.RasterBand(band, &frame_);
      } else {
        while (done_.load(std::memory_order_acquire) < begin + bands) std::this_thread::yield();
        renderer_.NoiseBand(band - static_cast<int>(bands), &frame_);
      }
      done_.fetch_add(1, std::memory_order_release);
      task = next_.load(std::memory_order_relaxed);
    }
  }

  sim_hil::SceneRenderer renderer_;
  sim_hil::RgbdFrame frame_;
  const std::int64_t tasks_;  // per frame
  std::atomic<std::int64_t> end_{0}, next_{0}, done_{0};
  std::atomic<std::uint32_t> wake_{0};
  std::atomic<bool> stop_{false};
  std::thread worker_;  // last: starts once the rest is built
};

SimRobot::SimRobot(sim_hil::ReferenceWorld& world, drivers::VirtualCanBus& bus, const drivers::DeviceConfig& config,
                   const SimRobotOptions& options, rt::VirtualClock* lockstep)
    : world_(world),
      bus_(bus),
      config_(config),
      options_(options),
      lockstep_(lockstep),
      kinematics_(config.arm.tool_length_m),
      drive_port_(bus.AddPort()),
      listener_(bus.AddPort()),
      drives_(config, drive_port_, HomeEmulatorOptions(config, options.home_B_m)),
      gripper_node_(config.GripperNode()),
      renderer_(options.camera),
      next_capture_ns_(options.start_ns) {
  if (gripper_node_ < 0) throw std::runtime_error("sim robot: the device configuration has no gripper");
  drivers::JointVector q;
  for (int j = 0; j < drivers::kArmJoints; ++j) q[j] = drives_.drive(config_.AxisNode(j)).position();
  const Eigen::Isometry3d X_WT = options_.X_WB * kinematics_.Forward(q);
  world_.AttachArmGripper({X_WT, sim_hil::kGripperMaxOpening_m, options_.gripper_force_n});
  last_tool_W_ = X_WT.translation();
  target_start_z_m_ = world_.Pose(world_.target_index()).p_W.z();
  if (options_.stream != nullptr) stream_render_ = std::make_unique<StreamRender>(options_.camera);
}

SimRobot::~SimRobot() = default;

void SimRobot::AdvanceTo(std::int64_t now_ns) {
  const double dt_s = world_.config().time_step_s;
  for (;;) {
    const std::int64_t t = options_.start_ns + std::llround(static_cast<double>(step_ + 1) * dt_s * 1e9);
    if (t > now_ns) break;
    PhysicsStep(t);
  }
  // The drives answer this cycle's SYNC before the controller's next Read.
  bus_.AdvanceTo(now_ns);
  drives_.Step(now_ns);
  Listen();
  // A frame taken during this period is handed over once the period's work is done, so that a
  // new request from the mission cannot race with the steps after it.
  if (frame_ready_) {
    frame_ready_ = false;
    observed_.store(true, std::memory_order_release);
    if (lockstep_ != nullptr) lockstep_->Hold(true);
  }
}

void SimRobot::PhysicsStep(std::int64_t t_ns) {
  bus_.AdvanceTo(t_ns);
  drives_.Step(t_ns);
  Listen();
  drivers::JointVector q;
  for (int j = 0; j < drivers::kArmJoints; ++j) q[j] = drives_.drive(config_.AxisNode(j)).position();
  const Eigen::Isometry3d X_WT = options_.X_WB * kinematics_.Forward(q);
  // A gripper held open by an object keeps pushing towards its target at the force limit.
  const sim_hil::DriveEmulator& gripper = drives_.drive(gripper_node_);
  const double opening_mm = object_width_mm_ >= 0.0 ? gripper.target() : gripper.position();
  arm_ = world_.StepArm({X_WT, 1e-3 * opening_mm, grip_scale_ * options_.gripper_force_n});
  ++step_;
  CoupleGripper(arm_.opening_m);
  const double dt_s = world_.config().time_step_s;
  if ((X_WT.translation() - last_tool_W_).norm() > 1e-3 * dt_s) motion_s_ += dt_s;
  last_tool_W_ = X_WT.translation();
  if (options_.stream != nullptr) {
    Stream(t_ns);
    return;
  }

  // A pending observation: the first settled step at or after the asked time.
  const std::int64_t after = observe_after_ns_.load(std::memory_order_acquire);
  if (after < 0 || t_ns < after) return;
  const bool timed_out = static_cast<double>(t_ns - after) * 1e-9 > world_.config().settle_max_s;
  if (!timed_out && !Settled()) return;
  Capture(t_ns);
  observe_after_ns_.store(-1, std::memory_order_relaxed);
  frame_ready_ = true;
}

std::int64_t SimRobot::physics_now_ns() const {
  return options_.start_ns + std::llround(static_cast<double>(step_) * world_.config().time_step_s * 1e9);
}

void SimRobot::Stream(std::int64_t t_ns) {
  // Capture at the first physics step at or after each frame time; the image is rendered
  // meanwhile and written once its latency has passed (a frame is due before the next capture:
  // latency below the frame period). A fresh noise draw per frame, deterministic in (seed, frame).
  if (t_ns >= next_capture_ns_) {
    if (captured_ns_ < 0) {
      stream_render_->Post(sim_hil::RenderBodies(world_),
                           models::HashKeys(options_.camera.noise.seed, frames_streamed_));
      captured_ns_ = t_ns;
    }
    ++captures_;
    next_capture_ns_ = options_.start_ns + std::llround(static_cast<double>(captures_) * 1e9 / options_.stream_rate_hz);
  }
  const double latency_ns = options_.stream_latency_s * 1e9 + static_cast<double>(camera_fault_.extra_latency_ns);
  if (captured_ns_ < 0 || static_cast<double>(t_ns - captured_ns_) < latency_ns) return;
  const sim_hil::RgbdFrame& f = stream_render_->Finish();
  ++frames_streamed_;
  const std::int64_t capture_ns = captured_ns_ - stamp_offset_ns_;
  captured_ns_ = -1;
  // A camera fault withholds the new frame: nothing (dropout), or the last one again (frozen).
  if (camera_fault_.dropout || (camera_fault_.frozen && sequence_ > 0)) {
    ++frames_withheld_;
    if (!camera_fault_.dropout) options_.stream->Write(last_depth_, last_rgb_, last_capture_ns_, sequence_);
    return;
  }
  options_.stream->Write(f.depth, f.rgb, capture_ns, ++sequence_);
  f.depth.copyTo(last_depth_);
  f.rgb.copyTo(last_rgb_);
  last_capture_ns_ = capture_ns;
}

void SimRobot::Capture(std::int64_t t_ns) {
  if (options_.render_frames) {
    bodies_ = sim_hil::RenderBodies(world_);
    bodies_ns_ = t_ns;
    return;
  }
  observation_ = rt::Observation{};
  observation_.world = sim_hil::ObservePlanar(world_);
  observation_.capture_ns = t_ns;
  observation_.target_found = true;
  // Ground truth: object i is the same body in every frame.
  observation_.object_ids.resize(static_cast<std::size_t>(observation_.world.state.num_objects));
  std::iota(observation_.object_ids.begin(), observation_.object_ids.end(), 0);
  const bool lifted = world_.Pose(world_.target_index()).p_W.z() - target_start_z_m_ > 0.05;
  observation_.target_held = lifted && arm_.target_left && arm_.target_right;
}

void SimRobot::CoupleGripper(double world_opening_m) {
  sim_hil::DriveEmulator& gripper = drives_.drive(gripper_node_);
  const double world_mm = 1000.0 * world_opening_m, drive_mm = gripper.position(), target_mm = gripper.target();
  // Opened past what it held: nothing between the fingers any more.
  if (object_width_mm_ >= 0.0 && target_mm >= object_width_mm_) {
    object_width_mm_ = -1.0;
    gripper.SetObjectWidth(-1.0);
  }
  // Closing, and the world's pads stopped more than 1 mm wider than the drive: an object.
  if (object_width_mm_ < 0.0 && target_mm < drive_mm && world_mm > drive_mm + 1.0) {
    object_width_mm_ = world_mm;
    gripper.SetObjectWidth(world_mm);
  }
}

void SimRobot::Listen() {
  drivers::CanFrame f;
  while (listener_.Receive(f) == drivers::ReceiveStatus::kFrame) {
    HashFrame(f, &frames_hash_);
    ++frames_seen_;
  }
}

bool SimRobot::Settled() const {
  const sim_hil::WorldConfig& c = world_.config();
  const sim_hil::WorldState s = world_.Save();
  // A target between the pads moves with them: the scene settles without it (held long, a
  // squeezed block creeps and slips out in Bullet).
  const bool in_hand = arm_.target_left && arm_.target_right;
  for (std::size_t i = 0; i < s.objects.size(); ++i) {
    if (i < s.removed.size() && s.removed[i] != 0) continue;
    if (in_hand && static_cast<int>(i) == world_.target_index()) continue;
    if (s.objects[i].v_W.norm() >= c.settle_speed_mps || s.objects[i].w_W.norm() >= c.settle_angular_speed_radps)
      return false;
  }
  return true;
}

void SimRobot::AskFor(std::int64_t not_before_ns) {
  observed_.store(false, std::memory_order_relaxed);
  observe_after_ns_.store(not_before_ns, std::memory_order_release);
}

rt::Observation SimRobot::Observe(std::int64_t not_before_ns) {
  AskFor(not_before_ns);
  // Lockstep: let time run until the plant has the frame (it then holds the clock itself).
  while (!observed_.load(std::memory_order_acquire)) {
    if (lockstep_ != nullptr && lockstep_->held() && !observed_.load(std::memory_order_acquire)) lockstep_->Hold(false);
    std::this_thread::yield();
  }
  return observation_;
}

const std::string& SimRobot::name() const {
  static const std::string kName = "simulated camera";
  return kName;
}

void SimRobot::Want(std::int64_t not_before_ns) {
  if (not_before_ns != wanted_ns_) {
    wanted_ns_ = not_before_ns;
    AskFor(not_before_ns);
  }
  // Lockstep: while the request is pending, time runs. A held clock seen before the pending
  // request is a hold from before the capture (the capture clears the request, then holds), so
  // releasing it never lets time run past a frame the mission has not seen.
  if (lockstep_ != nullptr && lockstep_->held() && observe_after_ns_.load(std::memory_order_acquire) >= 0) {
    lockstep_->Hold(false);
  }
}

bool SimRobot::Grab(perception::CameraFrame* frame) {
  if (!observed_.exchange(false, std::memory_order_acq_rel)) return false;
  // A fresh noise draw per frame, deterministic in (seed, frame), as the harness draws it.
  ++frames_rendered_;
  sim_hil::RgbdFrame f;
  if (options_.camera.noise.enabled) {
    sim_hil::CameraConfig camera = options_.camera;
    camera.noise.seed = models::HashKeys(options_.camera.noise.seed, frames_rendered_ - 1);
    f = sim_hil::SceneRenderer(camera).RenderRgbd(bodies_);
  } else {
    f = renderer_.RenderRgbd(bodies_);
  }
  frame->input.depth = f.depth;
  frame->input.rgb = f.rgb;
  frame->input.camera = camera();
  frame->capture_ns = bodies_ns_;
  frame->sequence = frames_rendered_;
  return true;
}

rt::ControllerConfig SimulatedCell::Lockstep(rt::ControllerConfig config) {
  config.realtime.fifo_priority = 0;
  config.realtime.lock_memory = false;
  return config;
}

SimulatedCell::SimulatedCell(sim_hil::ReferenceWorld& world, rt::ControllerConfig config,
                             anytime_mcts::PushPlanner& planner, std::uint64_t bus_seed,
                             const std::optional<rt::CameraObserverConfig>& camera,
                             const sim_hil::CameraConfig& rendering)
    : config_(Lockstep(std::move(config))),
      bus_(drivers::VirtualBusOptions{.seed = bus_seed}),
      master_(bus_.AddPort()),
      robot_(world, bus_, config_.devices,
             SimRobotOptions{
                 .home_B_m = config_.mission.home_B_m, .render_frames = camera.has_value(), .camera = rendering},
             &clock_),
      camera_(camera ? std::make_unique<rt::CameraObserver>(robot_, *camera) : nullptr),
      controller_(config_, master_, clock_, camera_ ? static_cast<rt::Observer&>(*camera_) : robot_, planner, &robot_,
                  &clock_) {}

}  // namespace foresight::bench
