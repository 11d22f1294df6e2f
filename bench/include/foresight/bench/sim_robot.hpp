// The simulated robot on the other side of the controller's bus, in one process: the drive
// emulators on a virtual CAN bus, the reference world in arm mode, and the observer the mission
// sees. The world obeys the controller: each physics step the gripper's pose is the UR5e forward
// kinematics of the emulated joints, and the pad gap follows the emulated gripper drive; a gripper
// stopped by an object in the world is stopped there on the drive too.
//
// Time: the plant advances with the control cycle (LockstepPlant). Physics steps fall at
// k x WorldConfig::time_step_s (1/480 s) from the start; between two of them the emulators hold
// the last CSP set point (applied at SYNC) and integrate their first-order response to each step's
// time, so a 4 ms period covers one or two physics steps and nothing is interpolated.
//
// Observation: the first physics step at or after the asked time at which every object has
// settled (the reference world's settle speeds, at most settle_max_s); in lockstep the plant then
// holds the virtual clock, so the mission sees it at a fixed virtual time. Two ways to look: the
// ground truth (rt::Observer), or, with options.render_frames, as a camera source that renders
// the settled scene with the reference camera for the controller's perception thread (the
// request comes through Want, the frame through Grab, both on the perception thread). Object i of a ground-truth
// observation is the scenario's object i (Observation::object_ids = 0..n-1); perceived ones carry perception's track
// ids.
#pragma once

#include "foresight/drivers/device_config.hpp"
#include "foresight/drivers/ur5e_kinematics.hpp"
#include "foresight/drivers/virtual_can_bus.hpp"
#include "foresight/perception/camera_source.hpp"
#include "foresight/perception/shm_camera.hpp"
#include "foresight/rt/camera_observer.hpp"
#include "foresight/rt/control_cycle.hpp"
#include "foresight/rt/controller.hpp"
#include "foresight/rt/observer.hpp"
#include "foresight/sim_hil/drive_emulator.hpp"
#include "foresight/sim_hil/reference_world.hpp"
#include "foresight/sim_hil/rgbd_camera.hpp"

#include <atomic>
#include <cstdint>
#include <memory>
#include <optional>
#include <string>
#include <vector>

namespace foresight::bench {

// The emulated axes at power-up: the tool at `home_B_m` pointing down, the elbow up, the gripper
// open (the simulated robot's start; bench rt's too).
sim_hil::DriveEmulatorOptions HomeEmulatorOptions(const drivers::DeviceConfig& config, const Eigen::Vector3d& home_B_m);

struct SimRobotOptions {
  Eigen::Isometry3d X_WB = Eigen::Isometry3d::Identity();  // the arm's base in the world (published: the origin)
  Eigen::Vector3d home_B_m{0.45, 0.0, 0.30};               // tool point at power-up
  double gripper_force_n = 40.0;                           // per pad in the world
  std::int64_t start_ns = 0;                               // the controller clock's start
  bool render_frames = false;                              // a camera source, not ground truth
  sim_hil::CameraConfig camera{};                          // with render_frames or stream; noise drawn per frame
  // A streaming camera instead (foresight sim-hil and its in-process twin): a frame captured
  // every 1 / stream_rate_hz of simulated time and written into `stream` stream_latency_s later;
  // no observation handshake (the controller's rt::LockstepCamera waits for its frame). Must
  // outlive the robot. The robot then owns a render thread that draws each captured frame while
  // physics runs on (the frames are the same as drawn in line).
  perception::ShmCameraWriter* stream = nullptr;
  double stream_rate_hz = 30.0;
  double stream_latency_s = 0.020;
};

class SimRobot final : public rt::LockstepPlant, public rt::Observer, public perception::CameraSource {
 public:
  // The world, the bus and the configuration must outlive this object. Adds two ports to the bus
  // (the drives', and a listener that hashes every frame on the wire) and attaches the arm gripper.
  // Throws std::runtime_error when the home pose is out of reach.
  SimRobot(sim_hil::ReferenceWorld& world, drivers::VirtualCanBus& bus, const drivers::DeviceConfig& config,
           const SimRobotOptions& options, rt::VirtualClock* lockstep);
  ~SimRobot() override;  // joins the render thread
  SimRobot(const SimRobot&) = delete;
  SimRobot& operator=(const SimRobot&) = delete;

  // Cycle thread.
  void AdvanceTo(std::int64_t now_ns) override;
  // Mission thread: ground truth of the settled scene (see above).
  rt::Observation Observe(std::int64_t not_before_ns) override;
  // Perception thread, with render_frames: the settled scene as the reference camera sees it.
  const std::string& name() const override;
  const models::CameraModel& camera() const override { return renderer_.camera().model; }
  void Want(std::int64_t not_before_ns) override;
  bool Grab(perception::CameraFrame* frame) override;

  // Between runs (no thread running).
  std::uint64_t frames_hash() const { return frames_hash_; }  // FNV-1a over every frame on the wire
  std::uint64_t frames_seen() const { return frames_seen_; }
  double motion_s() const { return motion_s_; }  // time the wrist moved faster than 1 mm/s
  sim_hil::DriveEmulatorSet& drives() { return drives_; }
  const sim_hil::ArmGripperState& arm() const { return arm_; }
  std::uint64_t frames_streamed() const { return frames_streamed_; }
  // Camera faults of the streaming camera (cycle thread, between periods): frames not written
  // (dropout), the last frame re-sent with its number and capture time (frozen), frames written
  // later than the configured latency (a latency spike).
  struct CameraFault {
    bool dropout = false;
    bool frozen = false;
    std::int64_t extra_latency_ns = 0;
  };
  void SetCameraFault(const CameraFault& fault) { camera_fault_ = fault; }
  // A gripper losing its grip (slip): the pads squeeze with this fraction of their force.
  void SetGripScale(double scale) { grip_scale_ = scale; }
  std::uint64_t frames_withheld() const { return frames_withheld_; }  // dropped or re-sent instead
  // The streamed frames' capture stamps are simulated time minus this (the controller's clock,
  // when its session started later than the simulator). Cycle thread, between periods.
  void SetStampOffset(std::int64_t offset_ns) { stamp_offset_ns_ = offset_ns; }
  std::int64_t physics_now_ns() const;

 private:
  void PhysicsStep(std::int64_t t_ns);
  void CoupleGripper(double world_opening_m);
  void Listen();
  bool Settled() const;
  void Capture(std::int64_t t_ns);
  void AskFor(std::int64_t not_before_ns);
  void Stream(std::int64_t t_ns);
  class StreamRender;

  sim_hil::ReferenceWorld& world_;
  drivers::VirtualCanBus& bus_;
  const drivers::DeviceConfig& config_;
  SimRobotOptions options_;
  rt::VirtualClock* lockstep_;
  drivers::Ur5eKinematics kinematics_;
  drivers::VirtualCanPort& drive_port_;
  drivers::VirtualCanPort& listener_;
  sim_hil::DriveEmulatorSet drives_;
  int gripper_node_;
  std::int64_t step_ = 0;  // physics steps done
  sim_hil::ArmGripperState arm_{};
  Eigen::Vector3d last_tool_W_ = Eigen::Vector3d::Zero();
  double object_width_mm_ = -1.0;  // what the gripper drive is told it holds
  double target_start_z_m_ = 0.0;
  std::uint64_t frames_hash_ = 1469598103934665603ull, frames_seen_ = 0;
  double motion_s_ = 0.0;
  // Observation handshake: the mission asks, the cycle thread fills and flags.
  std::atomic<std::int64_t> observe_after_ns_{-1};
  std::int64_t observe_asked_ns_ = 0;
  std::atomic<bool> observed_{false};
  bool frame_ready_ = false;  // taken this period, handed over at its end (cycle thread only)
  rt::Observation observation_;
  // The camera: the settled scene's bodies (cycle thread), rendered on the perception thread.
  sim_hil::SceneRenderer renderer_;
  std::vector<sim_hil::RenderBody> bodies_;
  std::int64_t bodies_ns_ = 0;
  std::int64_t wanted_ns_ = -1;  // perception thread
  std::uint64_t frames_rendered_ = 0;
  // The streaming camera (cycle thread): the next capture, the captured scene awaiting its latency
  // (being rendered meanwhile).
  std::int64_t next_capture_ns_ = 0;
  std::uint64_t captures_ = 0, frames_streamed_ = 0;
  std::int64_t captured_ns_ = -1;                // -1: none waiting
  std::unique_ptr<StreamRender> stream_render_;  // with options.stream
  CameraFault camera_fault_{};
  double grip_scale_ = 1.0;
  std::uint64_t frames_withheld_ = 0, sequence_ = 0;  // sequence_: the last frame number written
  cv::Mat last_depth_, last_rgb_;                     // the last frame written (a frozen camera's)
  std::int64_t last_capture_ns_ = 0;
  std::int64_t stamp_offset_ns_ = 0;
};

// The controller and the simulated robot on one virtual bus, in lockstep on one virtual clock
// (`foresight run --sim`, bench retrieval --through controller). Real-time scheduling and memory
// locking are switched off: in lockstep they buy nothing. The controller sees the ground truth,
// or, with a camera configuration, rendered frames through its perception thread
// (rt::CameraObserver), as on the robot.
class SimulatedCell {
 public:
  // The world and the planner must outlive the cell; `bus_seed` seeds the bus's fault stream.
  SimulatedCell(sim_hil::ReferenceWorld& world, rt::ControllerConfig config, anytime_mcts::PushPlanner& planner,
                std::uint64_t bus_seed, const std::optional<rt::CameraObserverConfig>& camera = std::nullopt,
                const sim_hil::CameraConfig& rendering = {});
  rt::Controller& controller() { return controller_; }
  SimRobot& robot() { return robot_; }
  rt::CameraObserver* camera() { return camera_.get(); }  // null without a camera configuration

 private:
  static rt::ControllerConfig Lockstep(rt::ControllerConfig config);
  rt::ControllerConfig config_;
  rt::VirtualClock clock_{rt::TimePoint(rt::Nanoseconds(0))};
  drivers::VirtualCanBus bus_;
  drivers::VirtualCanPort& master_;
  SimRobot robot_;
  std::unique_ptr<rt::CameraObserver> camera_;  // with a camera configuration
  rt::Controller controller_;
};

}  // namespace foresight::bench
